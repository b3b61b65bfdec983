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
/// [`ConfigFileError::Parse`] with a one-line message, the line when known.
pub fn parse_scenario(text: &str, shown: String) -> Result<Scenario, ConfigFileError> {
    toml::from_str(text).map_err(|e: toml::de::Error| {
        let line = e.span().map(|span| text[..span.start.min(text.len())].lines().count().max(1));
        let message = e.message().lines().collect::<Vec<_>>().join(" ");
        ConfigFileError::Parse {
            path: shown,
            message: match line {
                Some(line) => format!("line {line}: {message}"),
                None => message,
            },
        }
    })
}
