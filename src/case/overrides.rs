//! `--set key.path=value` overrides, applied to the case text.
//!
//! The override is applied twice: to a plain `toml::Table` (which defines the result and
//! catches bad paths), and as a minimal edit of the text (so comments stay and line numbers in
//! later error messages still match the user's file). The text edit is used only when it parses
//! to exactly the table result; otherwise the table result is written out instead.

use std::path::PathBuf;

use toml::{Table, Value};

use super::check::did_you_mean;
use super::error::{CaseError, CaseErrorDetails, CaseErrorKind};
use super::raw::{parse_tree, Node, SNode};
use super::validate::SECTIONS;

fn err(assignment: &str, message: String) -> CaseError {
    CaseError::new(CaseErrorDetails {
        kind: CaseErrorKind::Override,
        file: PathBuf::new(),
        line_col: None,
        span: None,
        key: None,
        value: None,
        message: format!("--set {assignment}: {message}"),
        source_line: None,
    })
}

/// One step of a key path: a table key or an array index.
#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

/// `wall.0.roughness` or `wall[0].roughness` → [Key(wall), Index(0), Key(roughness)].
fn parse_path(assignment: &str, path: &str) -> Result<Vec<Seg>, CaseError> {
    let bad = |why: &str| {
        err(
            assignment,
            format!("`{path}` is not a key path ({why}); write e.g. numerics.dx=0.02 or wall.0.roughness=0.01"),
        )
    };
    let mut out = Vec::new();
    for piece in path.split('.') {
        let (name, mut rest) = match piece.find('[') {
            Some(i) => (&piece[..i], &piece[i..]),
            None => (piece, ""),
        };
        if name.is_empty() && rest.is_empty() {
            return Err(bad("empty component"));
        }
        if !name.is_empty() {
            if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
                return Err(bad("keys are letters, digits, '_' and '-'"));
            }
            match name.parse::<usize>() {
                Ok(i) if out.is_empty() => return Err(bad(&format!("it cannot start with the index {i}"))),
                Ok(i) => out.push(Seg::Index(i)),
                Err(_) => out.push(Seg::Key(name.to_string())),
            }
        }
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| bad("unclosed '['"))?;
            let idx = rest[1..close]
                .parse::<usize>()
                .map_err(|_| bad("an index in [..] must be a whole number"))?;
            if out.is_empty() {
                return Err(bad("it cannot start with an index"));
            }
            out.push(Seg::Index(idx));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(bad("unexpected text after ']'"));
            }
        }
    }
    Ok(out)
}

fn show_path(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
        match seg {
            Seg::Key(k) if s.is_empty() => s.push_str(k),
            Seg::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// The value of an override: a TOML value if it parses as one, else a string.
fn parse_value(text: &str) -> Value {
    if let Ok(mut t) = format!("v = {text}").parse::<Table>() {
        if t.len() == 1 {
            if let Some(v) = t.remove("v") {
                return v;
            }
        }
    }
    Value::String(text.to_string())
}

/// Checks the first keys of the path against the sections and their keys.
fn check_known(assignment: &str, segs: &[Seg]) -> Result<(), CaseError> {
    let Some(Seg::Key(section)) = segs.first() else {
        return Err(err(assignment, "the key path is empty".into()));
    };
    if !SECTIONS.contains(&section.as_str()) {
        let mut msg = format!("unknown section `{section}`; valid sections: {}", SECTIONS.join(", "));
        if let Some(hint) = did_you_mean(section, SECTIONS) {
            msg.push_str(&format!(" (did you mean `{hint}`?)"));
        }
        return Err(err(assignment, msg));
    }
    let (keys, at) = match section.as_str() {
        "fluid" | "wall" | "probe" => {
            if !matches!(segs.get(1), None | Some(Seg::Index(_))) {
                return Err(err(
                    assignment,
                    format!("`{section}` is a list of [[{section}]] entries: give an index, e.g. {section}.0.<key>"),
                ));
            }
            (super::validate::keys_of(section), 2)
        }
        _ => (super::validate::keys_of(section), 1),
    };
    if let Some(Seg::Key(k)) = segs.get(at) {
        if !keys.contains(&k.as_str()) {
            let full = show_path(&segs[..=at]);
            let mut msg = format!("unknown key `{full}`; valid keys: {}", keys.join(", "));
            if let Some(hint) = did_you_mean(k, keys) {
                msg.push_str(&format!(" (did you mean `{hint}`?)"));
            }
            return Err(err(assignment, msg));
        }
    }
    Ok(())
}

/// Sets `segs` to `value` in the plain table, creating missing tables.
fn set_in_table(assignment: &str, root: &mut Table, segs: &[Seg], value: Value) -> Result<(), CaseError> {
    let mut cur: &mut Value = root
        .entry(match &segs[0] {
            Seg::Key(k) => k.clone(),
            Seg::Index(_) => unreachable!("paths start with a key"),
        })
        .or_insert_with(|| Value::Table(Table::new()));
    if segs.len() == 1 {
        *cur = value;
        return Ok(());
    }
    for (n, seg) in segs.iter().enumerate().skip(1) {
        let last = n + 1 == segs.len();
        let here = show_path(&segs[..n]);
        cur = match (seg, cur) {
            (Seg::Key(k), Value::Table(t)) => {
                if last {
                    t.insert(k.clone(), value);
                    return Ok(());
                }
                t.entry(k.clone()).or_insert_with(|| Value::Table(Table::new()))
            }
            (Seg::Index(i), Value::Array(a)) => {
                let len = a.len();
                let Some(slot) = a.get_mut(*i) else {
                    return Err(err(
                        assignment,
                        format!(
                            "index {i} is out of range: `{here}` has {len} entr{}",
                            if len == 1 { "y" } else { "ies" }
                        ),
                    ));
                };
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            (Seg::Index(i), Value::Table(t)) if t.is_empty() => {
                return Err(err(assignment, format!("there is no `{here}` entry {i} to change")));
            }
            (Seg::Index(i), other) => {
                return Err(err(
                    assignment,
                    format!("`{here}` is {}, not a list: it has no index {i}", type_name(other)),
                ));
            }
            (Seg::Key(k), other) => {
                return Err(err(
                    assignment,
                    format!("`{here}` is {}, not a table: it has no key `{k}`", type_name(other)),
                ));
            }
        };
    }
    Ok(())
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// Tries to make the change as a small edit of the text. `None` when no simple edit applies.
fn patch_text(text: &str, segs: &[Seg], value_text: &str) -> Option<String> {
    let root = parse_tree(text).ok()?;
    let mut cur: &SNode = &root;
    let mut n = 0;
    while n < segs.len() {
        let next = match (&segs[n], &cur.node) {
            (Seg::Key(k), Node::Table(_)) => cur.get(k),
            (Seg::Index(i), Node::Array(items)) => items.get(*i),
            _ => return None,
        };
        match next {
            Some(child) => {
                cur = child;
                n += 1;
            }
            None => break,
        }
    }
    if n == segs.len() {
        // Replace an existing value, unless it is a whole [table] or [[array of tables]].
        let span = cur.span.clone()?;
        let written = text.get(span.clone())?;
        let header_table = match &cur.node {
            Node::Table(_) => !written.starts_with('{'),
            Node::Array(items) => items.iter().any(|i| {
                matches!(i.node, Node::Table(_))
                    && i.span
                        .as_ref()
                        .and_then(|s| text.get(s.clone()))
                        .is_none_or(|w| !w.starts_with('{'))
            }),
            _ => false,
        };
        if header_table {
            return None;
        }
        return Some(format!(
            "{}{value_text}{}",
            text.get(..span.start)?,
            text.get(span.end..)?
        ));
    }
    // Insert the remaining keys as a dotted key into the deepest existing table.
    let rest = &segs[n..];
    let mut dotted = Vec::new();
    for seg in rest {
        match seg {
            Seg::Key(k) => dotted.push(k.clone()),
            Seg::Index(_) => return None,
        }
    }
    let Node::Table(entries) = &cur.node else {
        return None;
    };
    if n == 0 {
        // A section that is not written yet: append it.
        if dotted.len() < 2 {
            return None;
        }
        let sep = if text.is_empty() || text.ends_with('\n') {
            ""
        } else {
            "\n"
        };
        return Some(format!(
            "{text}{sep}\n[{}]\n{} = {value_text}\n",
            dotted[0],
            dotted[1..].join(".")
        ));
    }
    let line = format!("{} = {value_text}", dotted.join("."));
    let span = cur.span.clone()?;
    let written = text.get(span.clone())?;
    if written.starts_with('{') {
        let body = if entries.is_empty() {
            format!("{{ {line} }}")
        } else {
            format!("{{ {line}, {}", written.get(1..)?)
        };
        return Some(format!("{}{body}{}", text.get(..span.start)?, text.get(span.end..)?));
    }
    if !written.starts_with('[') {
        return None;
    }
    // A [table] or [[table]]: the key goes after its last own line. If comment lines and then a
    // blank line follow, the blank line takes the key, so later line numbers do not move.
    let mut at = match text.get(span.end..)?.find('\n') {
        Some(i) => span.end + i + 1,
        None => {
            return Some(format!("{text}\n{line}\n"));
        }
    };
    let insert_at = at;
    while at < text.len() {
        let end = text[at..].find('\n').map_or(text.len(), |i| at + i);
        let this = text[at..end].trim();
        if this.is_empty() && end < text.len() {
            return Some(format!("{}{line}{}", &text[..at], &text[end..]));
        }
        if !this.starts_with('#') {
            break;
        }
        at = end + 1;
    }
    Some(format!("{}{line}\n{}", &text[..insert_at], &text[insert_at..]))
}

/// See [`apply_override`](super::apply_override).
pub(crate) fn apply(text: &str, assignment: &str) -> Result<String, CaseError> {
    let Some((path, value)) = assignment.split_once('=') else {
        return Err(err(
            assignment,
            "expected KEY=VALUE, e.g. numerics.dx=0.02 or turbulence.model=k".into(),
        ));
    };
    let (path, value) = (path.trim(), value.trim());
    let segs = parse_path(assignment, path)?;
    check_known(assignment, &segs)?;
    let value = parse_value(value);
    let value_text = value.to_string();

    let mut expected: Table = match text.parse::<Table>() {
        Ok(t) => t,
        Err(e) => {
            let at = e
                .span()
                .map(|s| {
                    let (l, c) = super::raw::line_col(text, s.start);
                    format!(" at line {l}, column {c}")
                })
                .unwrap_or_default();
            return Err(err(
                assignment,
                format!(
                    "the case file is not valid TOML{at} ({}); fix it before applying --set",
                    e.message().trim().replace('\n', "; ")
                ),
            ));
        }
    };
    set_in_table(assignment, &mut expected, &segs, value)?;

    if let Some(patched) = patch_text(text, &segs, &value_text) {
        if patched.parse::<Table>().ok().as_ref() == Some(&expected) {
            return Ok(patched);
        }
    }
    toml::to_string(&expected).map_err(|e| err(assignment, format!("cannot write the changed case: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths() {
        assert_eq!(
            parse_path("", "wall[0].motion.height").unwrap(),
            vec![
                Seg::Key("wall".into()),
                Seg::Index(0),
                Seg::Key("motion".into()),
                Seg::Key("height".into())
            ]
        );
        assert_eq!(
            parse_path("", "wall.0.roughness").unwrap(),
            parse_path("", "wall[0].roughness").unwrap()
        );
        assert!(parse_path("", "a..b").is_err());
        assert!(parse_path("", "a[x]").is_err());
        assert!(parse_path("", "0.a").is_err());
    }

    #[test]
    fn values() {
        assert_eq!(parse_value("0.02"), Value::Float(0.02));
        assert_eq!(parse_value("k"), Value::String("k".into()));
        assert_eq!(parse_value("\"k\""), Value::String("k".into()));
        assert_eq!(parse_value("1\nx = 2"), Value::String("1\nx = 2".into()));
    }
}
