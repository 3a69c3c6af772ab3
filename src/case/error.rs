//! The one error type of the case module.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// What went wrong, broadly; the message says the rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaseErrorKind {
    /// The case file (or a motion table file) could not be read.
    Io,
    /// The text is not valid TOML.
    Syntax,
    /// A key (or section) that the format does not have.
    UnknownKey,
    /// A required key is absent.
    MissingKey,
    /// A value of the wrong TOML type (a string where a number is needed, …).
    WrongType,
    /// A value of the right type but out of range, an unknown choice, or inconsistent with
    /// another value.
    InvalidValue,
    /// Two entries that must differ are the same (probe names, line fields).
    Duplicate,
    /// A motion table file has bad content.
    MotionTable,
    /// A `--set` override that cannot be applied.
    Override,
}

/// An error in a case file, with where it is and what would be valid.
///
/// `Display` gives one line, e.g.
/// `error: cases/dam_break.toml:12:6: numerics.dx = -0.01: must be a positive length in metres
/// (the initial particle spacing)`; a TOML syntax error adds the offending line of the file
/// and a caret under the column ([`CaseErrorDetails::source_line`]).
///
/// The details are boxed to keep `Result<_, CaseError>` small; read them through `Deref`
/// (`err.kind`, `err.key`, …) or [`CaseError::details`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct CaseError(Box<CaseErrorDetails>);

/// The parts of a [`CaseError`].
#[derive(Debug, Clone, PartialEq)]
pub struct CaseErrorDetails {
    /// The broad class of the error.
    pub kind: CaseErrorKind,
    /// The case file (as given to [`parse`](super::parse) or [`load`](super::load)). Empty for
    /// a `--set` override that cannot be applied, until [`CaseError::in_file`] names the file.
    pub file: PathBuf,
    /// 1-based line and column (in characters) in `file`, when known.
    pub line_col: Option<(usize, usize)>,
    /// Byte range in the case text, when known (for rendering a source snippet).
    pub span: Option<Range<usize>>,
    /// The dotted key, e.g. `numerics.dx`, `probe[2].at`, `wall[0].motion.height`.
    pub key: Option<String>,
    /// The offending value as written in the file (shortened to one line).
    pub value: Option<String>,
    /// What is wrong and what would be valid, e.g. `must be a positive length in metres`.
    pub message: String,
    /// The offending line of the file with a caret under the column, printed on the lines
    /// after the message (TOML syntax errors), e.g.
    ///
    /// ```text
    ///   |
    /// 3 | [numerics
    ///   |          ^
    /// ```
    pub source_line: Option<String>,
}

impl CaseError {
    /// An error from its parts.
    pub fn new(details: CaseErrorDetails) -> Self {
        CaseError(Box::new(details))
    }

    /// The parts of the error.
    pub fn details(&self) -> &CaseErrorDetails {
        &self.0
    }

    /// A file that cannot be read: names the path and the OS error.
    pub fn io(path: &Path, error: &std::io::Error) -> Self {
        CaseError::new(CaseErrorDetails {
            kind: CaseErrorKind::Io,
            file: path.to_path_buf(),
            line_col: None,
            span: None,
            key: None,
            value: None,
            message: format!("cannot read the case file: {error}"),
            source_line: None,
        })
    }

    /// The same error with the offending line of `text` and a caret under `span` shown after
    /// the message ([`CaseErrorDetails::source_line`]).
    pub(crate) fn with_source_line(mut self, text: &str, span: &Range<usize>) -> Self {
        self.0.source_line = Some(source_line(text, span));
        self
    }

    /// The same error, attributed to the case file `path` (for `--set` errors, which
    /// [`apply_override`](super::apply_override) reports without a file).
    pub fn in_file(mut self, path: &Path) -> Self {
        self.0.file = path.to_path_buf();
        self
    }
}

impl std::ops::Deref for CaseError {
    type Target = CaseErrorDetails;

    fn deref(&self) -> &CaseErrorDetails {
        &self.0
    }
}

impl CaseErrorDetails {
    /// Whether `Display` prints `key = value: ` before the message.
    fn shows_value(&self) -> bool {
        matches!(
            self.kind,
            CaseErrorKind::WrongType
                | CaseErrorKind::InvalidValue
                | CaseErrorKind::Duplicate
                | CaseErrorKind::MotionTable
        )
    }
}

impl fmt::Display for CaseErrorDetails {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("error: ")?;
        if !self.file.as_os_str().is_empty() {
            write!(f, "{}", self.file.display())?;
            if let Some((line, col)) = self.line_col {
                write!(f, ":{line}:{col}")?;
            }
            f.write_str(": ")?;
        }
        if self.shows_value() {
            match (&self.key, &self.value) {
                (Some(key), Some(value)) => write!(f, "{key} = {value}: ")?,
                (Some(key), None) => write!(f, "{key}: ")?,
                _ => {}
            }
        }
        f.write_str(&self.message)?;
        if let Some(lines) = &self.source_line {
            write!(f, "\n{lines}")?;
        }
        Ok(())
    }
}

/// The line of `text` holding byte `span.start`, numbered, with carets under the span (one at
/// least, none past the line's end), as the TOML parser's own messages show it:
///
/// ```text
///   |
/// 3 | [numerics
///   |          ^
/// ```
/// Tabs are shown as single spaces so that the caret stays under its character.
pub(crate) fn source_line(text: &str, span: &Range<usize>) -> String {
    let mut start = span.start.min(text.len());
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let line = text[line_start..line_end].trim_end_matches('\r').replace('\t', " ");
    let number = text[..line_start].matches('\n').count() + 1;
    let col = text[line_start..start].chars().count();
    let end = span.end.clamp(start, line_end);
    let width = text.get(start..end).map_or(1, |s| s.chars().count()).max(1);
    let width = width.min(line.chars().count().saturating_sub(col).max(1));
    let gutter = " ".repeat(number.to_string().len());
    format!(
        "{gutter} |\n{number} | {line}\n{gutter} | {}{}",
        " ".repeat(col),
        "^".repeat(width)
    )
}
