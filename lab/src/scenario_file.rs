//! A scenario file: TOML, read and parsed into a [`Scenario`], every error on one line.

use crate::scenario::Scenario;
use std::path::Path;

/// The config file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigFileError {
    /// It could not be read.
    #[error("cannot read config {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// A flag does not fit the scenario (one line).
    #[error("{0}")]
    Flag(String),
    /// It is not a valid scenario.
    #[error("invalid config {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// What is wrong, on one line.
        message: String,
    },
}

/// Parses a scenario file.
///
/// # Errors
/// [`ConfigFileError`] with a one-line message.
pub fn load_scenario(path: &Path) -> Result<Scenario, ConfigFileError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|source| ConfigFileError::Read { path: shown.clone(), source })?;
    parse_scenario(&text, shown)
}

/// Parses a scenario from TOML text, the file named `shown` in messages.
///
/// # Errors
/// [`ConfigFileError::Parse`] with a one-line message, its line and column when known.
pub fn parse_scenario(text: &str, shown: String) -> Result<Scenario, ConfigFileError> {
    toml::from_str(text).map_err(|e: toml::de::Error| {
        let message = e.message().lines().collect::<Vec<_>>().join(" ");
        ConfigFileError::Parse {
            path: shown,
            message: match e.span() {
                Some(span) => {
                    let (line, column) = line_and_column(text, span.start);
                    format!("line {line}, column {column}: {message}")
                }
                None => message,
            },
        }
    })
}

/// The line and column (both from 1, the column in characters) of the byte `offset` of `text`.
fn line_and_column(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset).unwrap_or(text);
    let line_start = before.rfind('\n').map_or(0, |newline| newline + 1);
    (before.matches('\n').count() + 1, before[line_start..].chars().count() + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(text: &str) -> String {
        parse_scenario(text, "f.toml".into()).unwrap_err().to_string()
    }

    #[test]
    fn an_error_is_reported_at_its_line_and_column() {
        // a field at the start of line 3 (the line before it ends in a newline)
        let unknown = message("scheme = \"wave\"\nn = 50\nbogus = 3\n");
        assert!(
            unknown.starts_with("invalid config f.toml: line 3, column 1: unknown field `bogus`"),
            "{unknown}"
        );
        let bad_type = message("scheme = \"wave\"\n  n = \"x\"\n");
        assert!(bad_type.starts_with("invalid config f.toml: line 2, column 7: invalid type"), "{bad_type}");
        assert!(!bad_type.contains('\n'));
    }

    #[test]
    fn lines_and_columns_count_characters_from_one() {
        assert_eq!(line_and_column("ab\nθx = 1", 5), (2, 2));
        assert_eq!(line_and_column("", 0), (1, 1));
        assert_eq!(line_and_column("a\n", 2), (2, 1));
    }
}
