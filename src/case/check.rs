//! Typed readers over the raw tree: each one checks one value and, when it is wrong, builds a
//! [`CaseError`] that names the key, quotes the value as written and says what would be valid.

use std::ops::Range;
use std::path::Path;

use super::error::{CaseError, CaseErrorDetails, CaseErrorKind};
use super::raw::{line_col, render, snippet, truncate, Node, SKey, SNode};

/// What the readers need to build errors: the text (for quoting and line numbers) and its file.
pub(crate) struct Ctx<'a> {
    pub text: &'a str,
    pub file: &'a Path,
}

/// Accepted range of a number.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Lim {
    /// Any finite number.
    Any,
    /// > 0.
    Pos,
    /// ≥ 0.
    NonNeg,
    /// lo ≤ x ≤ hi.
    Incl(f64, f64),
    /// 0 < x ≤ hi.
    PosUpTo(f64),
    /// lo < x < hi.
    Open(f64, f64),
    /// x ≥ lo.
    AtLeast(f64),
}

impl Lim {
    fn ok(self, x: f64) -> bool {
        match self {
            Lim::Any => true,
            Lim::Pos => x > 0.0,
            Lim::NonNeg => x >= 0.0,
            Lim::Incl(lo, hi) => (lo..=hi).contains(&x),
            Lim::PosUpTo(hi) => x > 0.0 && x <= hi,
            Lim::Open(lo, hi) => x > lo && x < hi,
            Lim::AtLeast(lo) => x >= lo,
        }
    }
}

impl<'a> Ctx<'a> {
    /// An error at `span`.
    pub fn error(
        &self,
        kind: CaseErrorKind,
        key: Option<String>,
        span: Option<Range<usize>>,
        value: Option<String>,
        message: String,
    ) -> CaseError {
        CaseError::new(CaseErrorDetails {
            kind,
            file: self.file.to_path_buf(),
            line_col: span.as_ref().map(|s| line_col(self.text, s.start)),
            span,
            key,
            value,
            message,
            source_line: None,
        })
    }

    /// The value of `node` as written in the file, on one line.
    pub fn written(&self, node: &SNode) -> Option<String> {
        if let (Node::Table(_), Some(span)) = (&node.node, &node.span) {
            // A [table] written with a header is not worth quoting; an inline table is.
            if !self.text.get(span.clone()).is_some_and(|t| t.starts_with('{')) {
                return None;
            }
        }
        let text = node
            .span
            .as_ref()
            .and_then(|s| snippet(self.text, s))
            .unwrap_or_else(|| truncate(&render(&node.node), 60));
        Some(text)
    }

    /// A value that has the right type but is not acceptable.
    pub fn invalid(&self, key: &str, node: &SNode, message: impl Into<String>) -> CaseError {
        self.error(
            CaseErrorKind::InvalidValue,
            Some(key.to_string()),
            node.span.clone(),
            self.written(node),
            message.into(),
        )
    }

    /// A value of the wrong TOML type; `what` describes a valid value.
    pub fn wrong_type(&self, key: &str, node: &SNode, what: &str) -> CaseError {
        self.error(
            CaseErrorKind::WrongType,
            Some(key.to_string()),
            node.span.clone(),
            self.written(node),
            format!("must be {what}; found {}", node.node.type_name()),
        )
    }

    /// A required key that is absent; `at` is the span of the table that should hold it.
    pub fn missing(&self, key: &str, at: Option<Range<usize>>, what: &str) -> CaseError {
        self.error(
            CaseErrorKind::MissingKey,
            Some(key.to_string()),
            at,
            None,
            format!("missing required key `{key}`: {what}"),
        )
    }
}

/// Joins a table path and a key: `("numerics", "dx")` → `numerics.dx`.
pub(crate) fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// Levenshtein distance, for "did you mean" hints.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The candidate closest to `word`, if it is close enough to be a likely typo.
pub(crate) fn did_you_mean<'c>(word: &str, candidates: &[&'c str]) -> Option<&'c str> {
    let word_l = word.to_lowercase();
    candidates
        .iter()
        .map(|c| (distance(&word_l, c), *c))
        .filter(|(d, c)| *d <= 2.max(c.len() / 4) && *d < c.len())
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// A table being read, with its dotted path.
pub(crate) struct Tbl<'a> {
    pub ctx: &'a Ctx<'a>,
    pub path: String,
    pub span: Option<Range<usize>>,
    pub entries: &'a [(SKey, SNode)],
}

impl<'a> Tbl<'a> {
    /// Opens `node` (absent = empty table) as the table `path`, rejecting keys not in `valid`.
    /// `what` describes the table, for wrong-type messages ("a table { min = [x, z], ... }").
    pub fn open(
        ctx: &'a Ctx<'a>,
        path: String,
        node: Option<&'a SNode>,
        valid: &[&str],
        what: &str,
    ) -> Result<Tbl<'a>, CaseError> {
        let t = Tbl::open_unchecked(ctx, path, node, what)?;
        t.check_keys(valid, "")?;
        Ok(t)
    }

    /// Like [`Tbl::open`], but leaves the key check to the caller (for tables whose valid keys
    /// depend on their `kind`).
    pub fn open_unchecked(
        ctx: &'a Ctx<'a>,
        path: String,
        node: Option<&'a SNode>,
        what: &str,
    ) -> Result<Tbl<'a>, CaseError> {
        let Some(node) = node else {
            return Ok(Tbl {
                ctx,
                path,
                span: None,
                entries: &[],
            });
        };
        let Node::Table(entries) = &node.node else {
            return Err(ctx.wrong_type(&path, node, what));
        };
        Ok(Tbl {
            ctx,
            path,
            span: node.span.clone(),
            entries,
        })
    }

    /// Rejects keys not in `valid`; `context` is appended to the message ("for kind = ...").
    pub fn check_keys(&self, valid: &[&str], context: &str) -> Result<(), CaseError> {
        for (k, _) in self.entries {
            if !valid.contains(&k.name.as_str()) {
                let full = join(&self.path, &k.name);
                let mut msg = format!("unknown key `{full}`{context}; valid keys: {}", valid.join(", "));
                if let Some(hint) = did_you_mean(&k.name, valid) {
                    msg.push_str(&format!(" (did you mean `{hint}`?)"));
                }
                return Err(self
                    .ctx
                    .error(CaseErrorKind::UnknownKey, Some(full), k.span.clone(), None, msg));
            }
        }
        Ok(())
    }

    /// Whether the table was written at all.
    pub fn present(&self) -> bool {
        self.span.is_some() || !self.entries.is_empty()
    }

    /// The dotted key of `k` in this table.
    pub fn key(&self, k: &str) -> String {
        join(&self.path, k)
    }

    /// The value of `k`, if written.
    pub fn get(&self, k: &str) -> Option<&'a SNode> {
        self.entries.iter().find(|(key, _)| key.name == k).map(|(_, v)| v)
    }

    /// The value of `k`, or a missing-key error.
    pub fn req(&self, k: &str, what: &str) -> Result<&'a SNode, CaseError> {
        self.get(k)
            .ok_or_else(|| self.ctx.missing(&self.key(k), self.span.clone(), what))
    }

    /// A sub-table (absent = empty).
    pub fn sub(&self, k: &str, valid: &[&str], what: &str) -> Result<Tbl<'a>, CaseError> {
        Tbl::open(self.ctx, self.key(k), self.get(k), valid, what)
    }

    /// An optional number.
    pub fn num(&self, k: &str, lim: Lim, what: &str) -> Result<Option<f64>, CaseError> {
        self.get(k)
            .map(|n| number(self.ctx, &self.key(k), n, lim, what))
            .transpose()
    }

    /// A number with a default.
    pub fn num_or(&self, k: &str, default: f64, lim: Lim, what: &str) -> Result<f64, CaseError> {
        Ok(self.num(k, lim, what)?.unwrap_or(default))
    }

    /// A required number.
    pub fn num_req(&self, k: &str, lim: Lim, what: &str) -> Result<f64, CaseError> {
        number(self.ctx, &self.key(k), self.req(k, what)?, lim, what)
    }

    /// A boolean with a default.
    pub fn bool_or(&self, k: &str, default: bool, what: &str) -> Result<bool, CaseError> {
        match self.get(k) {
            None => Ok(default),
            Some(n) => match n.node {
                Node::Bool(b) => Ok(b),
                _ => Err(self.ctx.wrong_type(&self.key(k), n, &format!("true or false ({what})"))),
            },
        }
    }

    /// A choice among named values, with a default.
    pub fn choice_or<T: Copy>(&self, k: &str, default: T, choices: &[(&str, T)], what: &str) -> Result<T, CaseError> {
        match self.get(k) {
            None => Ok(default),
            Some(n) => choice(self.ctx, &self.key(k), n, choices, what),
        }
    }

    /// An optional point `[x, z]`.
    pub fn point(&self, k: &str, what: &str) -> Result<Option<[f64; 2]>, CaseError> {
        self.get(k).map(|n| point(self.ctx, &self.key(k), n, what)).transpose()
    }

    /// A required point `[x, z]`.
    pub fn point_req(&self, k: &str, what: &str) -> Result<[f64; 2], CaseError> {
        point(self.ctx, &self.key(k), self.req(k, what)?, what)
    }

    /// A list of times (absent = empty), each ≥ 0, strictly increasing.
    pub fn times_or_empty(&self, k: &str, what: &str) -> Result<Vec<f64>, CaseError> {
        match self.get(k) {
            None => Ok(Vec::new()),
            Some(n) => times(self.ctx, &self.key(k), n, false, what),
        }
    }
}

/// A finite number (integers are accepted) within `lim`; `what` describes a valid value.
pub(crate) fn number(ctx: &Ctx, key: &str, node: &SNode, lim: Lim, what: &str) -> Result<f64, CaseError> {
    let x = match node.node {
        Node::Float(f) => f,
        Node::Int(i) => i as f64,
        _ => return Err(ctx.wrong_type(key, node, what)),
    };
    if !x.is_finite() {
        return Err(ctx.invalid(key, node, format!("must be {what}; nan and inf are not allowed")));
    }
    if !lim.ok(x) {
        return Err(ctx.invalid(key, node, format!("must be {what}")));
    }
    Ok(x)
}

/// An integer ≥ `min`.
pub(crate) fn integer(ctx: &Ctx, key: &str, node: &SNode, min: usize, what: &str) -> Result<usize, CaseError> {
    match node.node {
        Node::Int(i) if i >= 0 && (i as u64) >= min as u64 => {
            usize::try_from(i).map_err(|_| ctx.invalid(key, node, format!("must be {what}")))
        }
        Node::Int(_) => Err(ctx.invalid(key, node, format!("must be {what}"))),
        _ => Err(ctx.wrong_type(key, node, what)),
    }
}

/// A string.
pub(crate) fn string(ctx: &Ctx, key: &str, node: &SNode, what: &str) -> Result<String, CaseError> {
    match &node.node {
        Node::Str(s) => Ok(s.clone()),
        _ => Err(ctx.wrong_type(key, node, what)),
    }
}

/// `"a", "b", "c"`.
pub(crate) fn list_choices(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    quoted.join(", ")
}

/// One of the named `choices`; `what` names the thing chosen ("kernel").
pub(crate) fn choice<T: Copy>(
    ctx: &Ctx,
    key: &str,
    node: &SNode,
    choices: &[(&str, T)],
    what: &str,
) -> Result<T, CaseError> {
    let names: Vec<&str> = choices.iter().map(|(n, _)| *n).collect();
    let valid = list_choices(&names);
    let Node::Str(s) = &node.node else {
        return Err(ctx.wrong_type(key, node, &format!("a string naming the {what} ({valid})")));
    };
    if let Some((_, v)) = choices.iter().find(|(n, _)| n == s) {
        return Ok(*v);
    }
    let mut msg = format!("unknown {what}; valid choices: {valid}");
    if let Some(hint) = did_you_mean(s, &names) {
        msg.push_str(&format!(" (did you mean \"{hint}\"?)"));
    }
    Err(ctx.invalid(key, node, msg))
}

/// A point `[x, z]` of two finite numbers.
pub(crate) fn point(ctx: &Ctx, key: &str, node: &SNode, what: &str) -> Result<[f64; 2], CaseError> {
    let full = format!("{what}: two numbers [x, z] in metres");
    let Node::Array(items) = &node.node else {
        return Err(ctx.wrong_type(key, node, &full));
    };
    if items.len() != 2 {
        return Err(ctx.invalid(key, node, format!("must be {full}; found {} numbers", items.len())));
    }
    let x = number(
        ctx,
        &format!("{key}[0]"),
        &items[0],
        Lim::Any,
        &format!("a finite x coordinate in metres ({what})"),
    )?;
    let z = number(
        ctx,
        &format!("{key}[1]"),
        &items[1],
        Lim::Any,
        &format!("a finite z coordinate in metres ({what})"),
    )?;
    Ok([x, z])
}

/// A list of at least `min_len` points, no two consecutive ones equal.
pub(crate) fn point_list(
    ctx: &Ctx,
    key: &str,
    node: &SNode,
    min_len: usize,
    what: &str,
) -> Result<Vec<[f64; 2]>, CaseError> {
    let full = format!("{what}: a list of at least {min_len} points [[x, z], ...] in metres");
    let Node::Array(items) = &node.node else {
        return Err(ctx.wrong_type(key, node, &full));
    };
    let mut points = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let p = point(ctx, &format!("{key}[{i}]"), item, &format!("point {i} of the {what}"))?;
        if let Some(prev) = points.last() {
            if *prev == p {
                return Err(ctx.invalid(
                    &format!("{key}[{i}]"),
                    item,
                    format!(
                        "point {i} repeats point {}: consecutive points must differ (a zero-length segment has no normal)",
                        i - 1
                    ),
                ));
            }
        }
        points.push(p);
    }
    if points.len() < min_len {
        return Err(ctx.invalid(key, node, format!("must be {full}; found {}", points.len())));
    }
    Ok(points)
}

/// A list of simulated times, s, each ≥ 0 and strictly increasing; non-empty if `required`.
pub(crate) fn times(ctx: &Ctx, key: &str, node: &SNode, required: bool, what: &str) -> Result<Vec<f64>, CaseError> {
    let full = format!(
        "a list of simulated times in seconds, each ≥ 0, strictly increasing{} ({what})",
        if required { ", at least one" } else { "" }
    );
    let Node::Array(items) = &node.node else {
        return Err(ctx.wrong_type(key, node, &full));
    };
    if required && items.is_empty() {
        return Err(ctx.invalid(key, node, format!("must be {full}; the list is empty")));
    }
    let mut out: Vec<f64> = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let k = format!("{key}[{i}]");
        let t = number(ctx, &k, item, Lim::NonNeg, "a simulated time in seconds, ≥ 0")?;
        if let Some(&prev) = out.last() {
            if t <= prev {
                return Err(ctx.invalid(
                    &k,
                    item,
                    format!("must be greater than the previous time {prev} s (times must increase strictly)"),
                ));
            }
        }
        out.push(t);
    }
    Ok(out)
}

/// The elements of an array of tables (`[[fluid]]`), absent = none.
pub(crate) fn table_array<'a>(ctx: &Ctx, name: &str, node: Option<&'a SNode>) -> Result<Vec<&'a SNode>, CaseError> {
    let Some(node) = node else {
        return Ok(Vec::new());
    };
    let Node::Array(items) = &node.node else {
        return Err(ctx.wrong_type(
            name,
            node,
            &format!("an array of tables: write [[{name}]] (double brackets), once per entry"),
        ));
    };
    for (i, item) in items.iter().enumerate() {
        if !matches!(item.node, Node::Table(_)) {
            return Err(ctx.wrong_type(
                &format!("{name}[{i}]"),
                item,
                &format!("a table: write [[{name}]] (double brackets), once per entry"),
            ));
        }
    }
    Ok(items.iter().collect())
}
