//! Command-line arguments, and how they override a scenario file.

use crate::scenario::{Preset, Scenario};
use clap::{Args, Parser, Subcommand};
use haptic_driver::rate::DownsampleRule;
use haptic_driver::scheme::SchemeKind;
use std::path::{Path, PathBuf};

/// Multirate wave transform haptics on a simulated (or real) 1-DOF device.
#[derive(Debug, Parser)]
#[command(name = "haptic", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run an experiment (default: the paper's virtual wall), record it, print its summary.
    Run(RunArgs),
    /// Channels, counts, time range, metadata and the energy audit of a recording.
    Inspect(InspectArgs),
    /// Write one CSV per channel of a recording.
    Export(ExportArgs),
    /// Draw a recording in the style of the paper's Fig. 6.
    Plot(PlotArgs),
}

/// `haptic inspect` options.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The recording.
    pub file: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `haptic export` options.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The recording.
    pub file: PathBuf,
    /// Folder for the CSV files (created if needed).
    #[arg(long, value_name = "DIR")]
    pub csv: PathBuf,
}

/// `haptic plot` options.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// The recording.
    pub file: PathBuf,
    /// The figure: `.png` or `.svg`.
    #[arg(short = 'o', long = "output", value_name = "FIG.png|FIG.svg")]
    pub output: PathBuf,
}

/// Scheme as named on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SchemeArg {
    /// The multirate wave transform.
    Wave,
    /// Power variables through the rate transitions, plus a controller damper.
    Conventional,
    /// VE updated every control period: the ideal reference.
    SingleRate,
}

/// Downsampling rule as named on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum DownsampleArg {
    /// The first sample of each VE period (the paper's).
    First,
    /// The mean over the VE period (passive).
    Mean,
}

/// `haptic run` options. Every option overrides the same parameter of `--config`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// Control scheme.
    #[arg(long, value_enum)]
    pub scheme: Option<SchemeArg>,
    /// Built-in experiment.
    #[arg(long, value_enum)]
    pub scenario: Option<Preset>,
    /// Wave impedance b, N·m·s/rad (> 0).
    #[arg(long)]
    pub b: Option<f64>,
    /// Rate ratio n = T_ve / T (integer >= 1).
    #[arg(long)]
    pub n: Option<u32>,
    /// Control period T, s.
    #[arg(long)]
    pub period: Option<f64>,
    /// Wall stiffness K, N·m/rad.
    #[arg(long)]
    pub stiffness: Option<f64>,
    /// Wall damping D, N·m·s/rad.
    #[arg(long = "wall-damping")]
    pub wall_damping: Option<f64>,
    /// Controller damper B of the conventional scheme, N·m·s/rad.
    #[arg(long)]
    pub damping: Option<f64>,
    /// Downsampling rule on u (wave) or velocity (conventional).
    #[arg(long, value_enum)]
    pub downsample: Option<DownsampleArg>,
    /// Duration, s.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Seed of everything random.
    #[arg(long)]
    pub seed: Option<u64>,
    /// TOML file with every parameter (see `examples/paper-wall.toml`).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Print one JSON object instead of the readable summary.
    #[arg(long)]
    pub json: bool,
    /// Where to record the run (MCAP).
    #[arg(long, value_name = "PATH", default_value = "run.mcap")]
    pub out: PathBuf,
    /// Do not record.
    #[arg(long)]
    pub no_record: bool,
}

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
    toml::from_str(&text).map_err(|e: toml::de::Error| {
        let line = e.span().map(|span| text[..span.start].lines().count().max(1));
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

impl RunArgs {
    /// The scenario: the config file (or the defaults), then every flag given.
    ///
    /// # Errors
    /// [`ConfigFileError`] if the config file is unreadable or invalid.
    pub fn scenario(&self) -> Result<Scenario, ConfigFileError> {
        let mut s = match &self.config {
            Some(path) => load_scenario(path)?,
            None => Scenario::default(),
        };
        if let Some(scheme) = self.scheme {
            s.scheme = match scheme {
                SchemeArg::Wave => SchemeKind::Wave,
                SchemeArg::Conventional => SchemeKind::Conventional,
                SchemeArg::SingleRate => SchemeKind::SingleRate,
            };
        }
        if let Some(rule) = self.downsample {
            s.downsample = match rule {
                DownsampleArg::First => DownsampleRule::First,
                DownsampleArg::Mean => DownsampleRule::Mean,
            };
        }
        let set = |target: &mut f64, value: Option<f64>| {
            if let Some(v) = value {
                *target = v;
            }
        };
        set(&mut s.b, self.b);
        set(&mut s.period_s, self.period);
        set(&mut s.wall.stiffness_nm_per_rad, self.stiffness);
        set(&mut s.wall.damping_nms_per_rad, self.wall_damping);
        set(&mut s.damping_nms_per_rad, self.damping);
        set(&mut s.duration_s, self.duration);
        s.scenario = self.scenario.unwrap_or(s.scenario);
        s.n = self.n.unwrap_or(s.n);
        s.seed = self.seed.unwrap_or(s.seed);
        Ok(s)
    }
}
