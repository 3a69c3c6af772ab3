//! The raw layer: the TOML document as a tree of nodes that remember where they were written.
//!
//! `toml::Spanned<T>` fails when the deserializer has no span for a value (implicit tables,
//! date-times), so this module speaks serde_spanned's private protocol itself and falls back to
//! "no span" instead of failing. A unit test checks that spans do arrive, so a change of that
//! protocol in a future toml release shows up as a failing test rather than as silently missing
//! line numbers.

use std::fmt;
use std::ops::Range;

use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};

const SPANNED_NAME: &str = "$__serde_spanned_private_Spanned";
const SPANNED_START: &str = "$__serde_spanned_private_start";
const SPANNED_END: &str = "$__serde_spanned_private_end";
const SPANNED_VALUE: &str = "$__serde_spanned_private_value";
const SPANNED_FIELDS: &[&str] = &[SPANNED_START, SPANNED_END, SPANNED_VALUE];
const DATETIME_KEY: &str = "$__toml_private_datetime";

/// A TOML value with the byte range it was written at, when the parser reported one.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SNode {
    pub span: Option<Range<usize>>,
    pub node: Node,
}

/// A table key with the byte range it was written at.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SKey {
    pub span: Option<Range<usize>>,
    pub name: String,
}

/// One TOML value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Node {
    Str(String),
    Int(i64),
    Float(f64),
    Bool(bool),
    Datetime(String),
    Array(Vec<SNode>),
    Table(Vec<(SKey, SNode)>),
}

impl Node {
    /// The TOML type name, for "found a string" messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Node::Str(_) => "a string",
            Node::Int(_) => "an integer",
            Node::Float(_) => "a float",
            Node::Bool(_) => "a boolean",
            Node::Datetime(_) => "a date-time",
            Node::Array(_) => "an array",
            Node::Table(_) => "a table",
        }
    }
}

impl SNode {
    /// The entry `key` of a table node.
    pub fn get(&self, key: &str) -> Option<&SNode> {
        match &self.node {
            Node::Table(entries) => entries.iter().find(|(k, _)| k.name == key).map(|(_, v)| v),
            _ => None,
        }
    }
}

/// Parses TOML text into the spanned tree.
pub(crate) fn parse_tree(text: &str) -> Result<SNode, toml::de::Error> {
    let root: Node = toml::from_str(text)?;
    Ok(SNode { span: None, node: root })
}

/// 1-based line and column (in characters) of a byte offset.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = before[line_start..].chars().count() + 1;
    (line, col)
}

/// The text of `span`, on one line and at most 60 characters long.
pub(crate) fn snippet(text: &str, span: &Range<usize>) -> Option<String> {
    let raw = text.get(span.clone())?;
    let one_line: String = raw.split_whitespace().collect::<Vec<_>>().join(" ");
    if one_line.is_empty() {
        return None;
    }
    Some(truncate(&one_line, 60))
}

/// Shortens `s` to `max` characters, marking the cut with an ellipsis.
pub(crate) fn truncate(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_string()
    } else {
        let mut out: String = s.chars().take(max - 1).collect();
        out.push('…');
        out
    }
}

/// Writes a node back as compact TOML-like text (used when a value has no span).
pub(crate) fn render(node: &Node) -> String {
    match node {
        Node::Str(s) => format!("{s:?}"),
        Node::Int(i) => i.to_string(),
        Node::Float(f) => render_float(*f),
        Node::Bool(b) => b.to_string(),
        Node::Datetime(d) => d.clone(),
        Node::Array(items) => {
            let parts: Vec<String> = items.iter().map(|i| render(&i.node)).collect();
            format!("[{}]", parts.join(", "))
        }
        Node::Table(entries) => {
            let parts: Vec<String> = entries
                .iter()
                .map(|(k, v)| format!("{} = {}", k.name, render(&v.node)))
                .collect();
            format!("{{ {} }}", parts.join(", "))
        }
    }
}

fn render_float(f: f64) -> String {
    if f.is_nan() {
        "nan".into()
    } else if f.is_infinite() {
        if f > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        let s = f.to_string();
        if s.contains('.') || s.contains('e') {
            s
        } else {
            format!("{s}.0")
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Deserialisation

impl<'de> Deserialize<'de> for SNode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_struct(SPANNED_NAME, SPANNED_FIELDS, SNodeVisitor)
    }
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NodeVisitor)
    }
}

impl<'de> Deserialize<'de> for SKey {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_struct(SPANNED_NAME, SPANNED_FIELDS, SKeyVisitor)
    }
}

struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = Node;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a TOML value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Node, E> {
        Ok(Node::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Node, E> {
        Ok(Node::Int(v))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Node, E> {
        i64::try_from(v)
            .map(Node::Int)
            .map_err(|_| E::custom("integer out of range"))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Node, E> {
        Ok(Node::Float(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<Node, E> {
        Ok(Node::Str(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> Result<Node, E> {
        Ok(Node::Str(v))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Node, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element::<SNode>()? {
            items.push(item);
        }
        Ok(Node::Array(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
        let first = map.next_key::<SKey>()?;
        table_body(first, map)
    }
}

/// Reads a table whose first key has already been taken from `map`.
fn table_body<'de, A: MapAccess<'de>>(first: Option<SKey>, mut map: A) -> Result<Node, A::Error> {
    let Some(first) = first else {
        return Ok(Node::Table(Vec::new()));
    };
    if first.name == DATETIME_KEY {
        let text: String = map.next_value()?;
        return Ok(Node::Datetime(text));
    }
    let mut entries = vec![(first, map.next_value::<SNode>()?)];
    while let Some(key) = map.next_key::<SKey>()? {
        let value = map.next_value::<SNode>()?;
        entries.push((key, value));
    }
    Ok(Node::Table(entries))
}

struct SNodeVisitor;

impl SNodeVisitor {
    fn bare(node: Node) -> SNode {
        SNode { span: None, node }
    }
}

impl<'de> Visitor<'de> for SNodeVisitor {
    type Value = SNode;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a TOML value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<SNode, E> {
        Ok(Self::bare(Node::Bool(v)))
    }
    fn visit_i64<E>(self, v: i64) -> Result<SNode, E> {
        Ok(Self::bare(Node::Int(v)))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<SNode, E> {
        NodeVisitor.visit_u64(v).map(Self::bare)
    }
    fn visit_f64<E>(self, v: f64) -> Result<SNode, E> {
        Ok(Self::bare(Node::Float(v)))
    }
    fn visit_str<E>(self, v: &str) -> Result<SNode, E> {
        Ok(Self::bare(Node::Str(v.to_string())))
    }
    fn visit_string<E>(self, v: String) -> Result<SNode, E> {
        Ok(Self::bare(Node::Str(v)))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<SNode, A::Error> {
        NodeVisitor.visit_seq(seq).map(Self::bare)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<SNode, A::Error> {
        let first = map.next_key::<SKey>()?;
        match first {
            Some(k) if k.name == SPANNED_START => {
                let (start, end, node) = spanned_rest::<A, Node>(map)?;
                Ok(SNode {
                    span: Some(start..end),
                    node,
                })
            }
            other => table_body(other, map).map(Self::bare),
        }
    }
}

/// Reads the end and the value of the spanned protocol once its start key has been seen.
fn spanned_rest<'de, A: MapAccess<'de>, T: Deserialize<'de>>(mut map: A) -> Result<(usize, usize, T), A::Error> {
    let start: usize = map.next_value()?;
    let mut end = None;
    let mut value = None;
    while let Some(k) = map.next_key::<String>()? {
        match k.as_str() {
            SPANNED_END => end = Some(map.next_value::<usize>()?),
            SPANNED_VALUE => value = Some(map.next_value::<T>()?),
            _ => return Err(de::Error::custom("unexpected key in a spanned value")),
        }
    }
    match (end, value) {
        (Some(end), Some(value)) => Ok((start, end.max(start), value)),
        _ => Err(de::Error::custom("incomplete spanned value")),
    }
}

struct SKeyVisitor;

impl<'de> Visitor<'de> for SKeyVisitor {
    type Value = SKey;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a table key")
    }
    fn visit_str<E>(self, v: &str) -> Result<SKey, E> {
        Ok(SKey {
            span: None,
            name: v.to_string(),
        })
    }
    fn visit_string<E>(self, v: String) -> Result<SKey, E> {
        Ok(SKey { span: None, name: v })
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<SKey, A::Error> {
        match map.next_key::<String>()? {
            Some(k) if k == SPANNED_START => {
                let (start, end, name) = spanned_rest::<A, String>(map)?;
                Ok(SKey {
                    span: Some(start..end),
                    name,
                })
            }
            _ => Err(de::Error::custom("expected a table key")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn span_text<'a>(text: &'a str, n: &SNode) -> &'a str {
        &text[n.span.clone().expect("span")]
    }

    #[test]
    fn spans_arrive_for_values_keys_and_nested_items() {
        let text = "[numerics]\ndx = 0.01\n[[wall]]\npolyline = [[0.0, 1.0], [2.0, 3.0]]\n\
                    motion = { kind = \"sine\", amplitude = 0.05 }\n";
        let root = parse_tree(text).unwrap();
        let dx = root.get("numerics").unwrap().get("dx").unwrap();
        assert_eq!(span_text(text, dx), "0.01");
        let Node::Table(entries) = &root.get("numerics").unwrap().node else {
            panic!()
        };
        assert_eq!(&text[entries[0].0.span.clone().unwrap()], "dx");
        let Node::Array(walls) = &root.get("wall").unwrap().node else {
            panic!()
        };
        let poly = walls[0].get("polyline").unwrap();
        let Node::Array(points) = &poly.node else { panic!() };
        assert_eq!(span_text(text, &points[1]), "[2.0, 3.0]");
        let amp = walls[0].get("motion").unwrap().get("amplitude").unwrap();
        assert_eq!(span_text(text, amp), "0.05");
    }

    #[test]
    fn datetimes_and_implicit_tables_do_not_fail() {
        let text = "[a.b.c]\nwhen = 1979-05-27T07:32:00Z\nx = 1\n";
        let root = parse_tree(text).unwrap();
        let c = root.get("a").unwrap().get("b").unwrap().get("c").unwrap();
        assert!(matches!(c.get("when").unwrap().node, Node::Datetime(_)));
        assert_eq!(c.get("x").unwrap().node, Node::Int(1));
    }

    #[test]
    fn line_col_counts_characters() {
        let text = "ab\nçd = 1";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 3), (2, 1));
        assert_eq!(line_col(text, 6), (2, 3));
        assert_eq!(line_col(text, 1000), (2, 7));
    }
}
