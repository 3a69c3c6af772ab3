//! Case files: the TOML schema as plain Rust data ([`Case`] and friends), the parser with its
//! error messages ([`CaseError`]), `--set` overrides and writing the case back out.
//!
//! The format is documented key by key in `docs/case-format.md`.
//!
//! ```
//! let text = r#"
//! [case]
//! name = "tiny"
//! end_time = 0.1
//! [numerics]
//! dx = 0.01
//! [[fluid]]
//! box = { min = [0.0, 0.0], max = [0.1, 0.1] }
//! "#;
//! let case = plunge::case::parse(text, std::path::Path::new("tiny.toml")).unwrap();
//! assert_eq!(case.numerics.h, 1.5);
//! let again = plunge::case::parse(&plunge::case::to_toml(&case), "tiny.toml".as_ref()).unwrap();
//! assert_eq!(again, case);
//! ```

mod check;
mod error;
mod overrides;
mod raw;
pub mod schema;
mod table_file;
mod validate;

use std::path::Path;

pub use error::{CaseError, CaseErrorDetails, CaseErrorKind};
pub use schema::*;
pub use validate::min_wall_layers;

/// Reads and parses the case file at `path`.
///
/// Relative motion-table paths are resolved against the folder of `path`.
pub fn load(path: &Path) -> Result<Case, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|e| CaseError::io(path, &e))?;
    parse(&text, path)
}

/// Parses case text. `source` names the file in error messages, and relative motion-table
/// paths are resolved against its folder.
///
/// Never panics; every problem is a [`CaseError`] naming the key, the value as written, and
/// what would be valid.
pub fn parse(text: &str, source: &Path) -> Result<Case, CaseError> {
    let ctx = check::Ctx { text, file: source };
    let root = raw::parse_tree(text).map_err(|e| {
        let span = e.span();
        let message = e
            .message()
            .trim()
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join("; ");
        let error = ctx.error(
            CaseErrorKind::Syntax,
            None,
            span.clone(),
            None,
            format!("invalid TOML: {message}"),
        );
        match span {
            Some(span) => error.with_source_line(text, &span),
            None => error,
        }
    })?;
    validate::build(&ctx, &root, source)
}

/// Applies one `--set` override to case text and returns the changed text.
///
/// `assignment` is `KEY=VALUE`. KEY is a dotted path into the tables: `numerics.dx`,
/// `case.end_time`, `turbulence.model`, `wall.0.roughness` (or `wall[0].roughness`) for the
/// first `[[wall]]`. VALUE is read as a TOML value (`0.02`, `[0, -9.81]`, `true`,
/// `{ kind = "constant", value = 0.01 }`) and, when it is not one, as a string (`k`,
/// `adaptive`). An unknown section, an unknown key of a section, or an index out of range is an
/// error; the value itself is checked when the result is parsed. Comments and layout are kept
/// wherever the change can be made in place.
pub fn apply_override(text: &str, assignment: &str) -> Result<String, CaseError> {
    overrides::apply(text, assignment)
}

/// The case as run, every default filled in, as TOML that [`parse`] reads back to the same
/// [`Case`] (motion tables are read again from their absolute paths).
pub fn to_toml(case: &Case) -> String {
    let body = toml::to_string(case).unwrap_or_else(|e| format!("# plunge could not write this case: {e}\n"));
    format!("# The case as run by plunge, with every default filled in.\n\n{body}")
}
