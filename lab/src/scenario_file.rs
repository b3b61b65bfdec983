//! A scenario file: TOML, read and parsed into a [`Scenario`], every error on one line.

use crate::scenario::Scenario;
use crate::space::scenario::SpaceDevice;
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
    let one_axis = match device_kind(text) {
        None => std::borrow::Cow::Borrowed(text),
        Some(kind) if kind.get_ref() == HANDLE => std::borrow::Cow::Owned(without_kind(text, &kind)),
        Some(kind) if kind.get_ref().parse::<SpaceDevice>().is_ok() => {
            return Err(ConfigFileError::Flag(format!(
                "{shown} describes a multi-axis device ([device] kind = \"{}\"): `haptic run --config` runs it; this command takes a one-axis scenario",
                kind.get_ref()
            )))
        }
        Some(kind) => {
            let (line, column) = line_and_column(text, kind.span().start);
            return Err(ConfigFileError::Parse {
                path: shown,
                message: format!(
                    "line {line}, column {column}: unknown device kind '{}' (one of: {HANDLE}, {})",
                    kind.get_ref(),
                    SpaceDevice::ALL.map(SpaceDevice::name).join(", ")
                ),
            });
        }
    };
    toml::from_str(&one_axis).map_err(|e| parse_error(text, shown, &e))
}

/// The kind of the one-axis device, `[device] kind = "handle"` (the default when unsaid).
pub const HANDLE: &str = "handle";

/// `[device] kind` of a scenario's TOML text, where it is said (`None`: not said, or text
/// that is not TOML, which the parse then reports).
#[must_use]
pub fn device_kind(text: &str) -> Option<toml::Spanned<String>> {
    #[derive(serde::Deserialize)]
    struct Probe {
        device: Option<ProbeDevice>,
    }
    #[derive(serde::Deserialize)]
    struct ProbeDevice {
        kind: Option<toml::Spanned<String>>,
    }
    toml::from_str::<Probe>(text).ok()?.device?.kind
}

/// `text` with its `kind = "…"` at `kind` (and an inline table's comma after it) blanked out
/// with spaces, so that every other line and column stays where it was.
fn without_kind(text: &str, kind: &toml::Spanned<String>) -> String {
    let (start, end) = (kind.span().start, kind.span().end);
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let key = text[line_start..start].rfind("kind").map_or(start, |i| line_start + i);
    let after = &text[end..];
    let comma = after.len() - after.trim_start_matches([' ', '\t']).len();
    let end = if after[comma..].starts_with(',') { end + comma + 1 } else { end };
    let mut out = String::with_capacity(text.len());
    out.push_str(&text[..key]);
    out.extend(std::iter::repeat_n(' ', text[key..end].chars().count()));
    out.push_str(&text[end..]);
    out
}

/// A TOML error of `text` (the file `shown`) on one line, at its line and column when known.
pub(crate) fn parse_error(text: &str, shown: String, e: &toml::de::Error) -> ConfigFileError {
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
}

/// The line and column (both from 1, the column in characters) of the byte `offset` of `text`.
pub(crate) fn line_and_column(text: &str, offset: usize) -> (usize, usize) {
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
    fn the_one_axis_device_may_say_its_kind_and_others_are_refused() {
        let said = "scheme = \"wave\"\n[device]\nkind = \"handle\"\ncounts_per_rev = 1000\n";
        assert_eq!(parse_scenario(said, "f.toml".into()).unwrap().device.counts_per_rev, 1000);
        let inline = "device = { kind = \"handle\", counts_per_rev = 2000 }\n";
        assert_eq!(parse_scenario(inline, "f.toml".into()).unwrap().device.counts_per_rev, 2000);
        // the lines after it are reported where they are
        let after = message("[device]\nkind = \"handle\"\nbogus = 1\n");
        assert!(after.contains("line 3, column 1: unknown field `bogus`"), "{after}");
        let multi = message("[device]\nkind = \"pantograph\"\n");
        assert!(multi.contains("describes a multi-axis device"), "{multi}");
        let unknown = message("[device]\nkind = \"phantom\"\n");
        assert!(
            unknown.contains(
                "line 2, column 8: unknown device kind 'phantom' (one of: handle, pantograph, cartesian)"
            ),
            "{unknown}"
        );
    }

    #[test]
    fn lines_and_columns_count_characters_from_one() {
        assert_eq!(line_and_column("ab\nθx = 1", 5), (2, 2));
        assert_eq!(line_and_column("", 0), (1, 1));
        assert_eq!(line_and_column("a\n", 2), (2, 1));
    }
}
