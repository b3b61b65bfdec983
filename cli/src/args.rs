//! Command-line arguments, and how they override a scenario file.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};
use haptic_analysis::passivity::scattering::Block;
use haptic_driver::rate::DownsampleRule;
use haptic_driver::scheme::SchemeKind;
use haptic_lab::environment::VeParams;
use haptic_lab::scenario::{Preset, Scenario};
use haptic_lab::scenario_file::{load_scenario, ConfigFileError};
use haptic_lab::space::scenario::{Space, SpaceDevice, SpaceVe};
use haptic_ve::Integration;
use std::path::PathBuf;
use std::str::FromStr;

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
    /// Draw a recording in the style of the paper's Fig. 6 (a multi-axis one: position, force
    /// and energies per direction, torques per joint).
    Plot(PlotArgs),
    /// Analyses: `scattering` (norms of the rate transitions), `energy` (audits), `impedance`
    /// (the rendered impedance, a Bode plot).
    #[command(subcommand)]
    Analyze(AnalyzeCommand),
    /// Many runs: `stability` (maps), `zwidth` (the Z-width), `rendering` (felt stiffness
    /// against ripple), `shootout` (every scheme over stiffness, rate, delay and loss).
    #[command(subcommand)]
    Sweep(SweepCommand),
    /// Serve the VE half over UDP to one haptic side at a time (`run --ve-at udp:ADDR`; a
    /// multi-axis run's too).
    ServeVe(ServeVeArgs),
    /// Run the device side (haptic half, simulated handle, safety) as a separate real-time
    /// process, standing in for a board, for `run --backend udp:ADDR|serial:PATH`.
    Device(DeviceArgs),
    /// Print a shell's completions for `haptic` (e.g. `haptic completions bash >
    /// ~/.local/share/bash-completion/completions/haptic`).
    Completions(CompletionsArgs),
    /// Print the manual page of `haptic` (roff: `haptic man > haptic.1; man ./haptic.1`).
    Man,
}

/// `haptic completions` options.
#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// `haptic serve-ve` options.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ServeVeArgs {
    /// The UDP address to serve on (default bind 127.0.0.1; another address is explicit).
    #[arg(long, value_name = "ADDR")]
    pub udp: std::net::SocketAddr,
    /// Serve one connection, then exit (0 if it ended with the haptic side's stop).
    #[arg(long)]
    pub once: bool,
    /// A connection ends when the haptic side has been silent for this long, ms (1 to
    /// 60 000). Default: the timeout its hello asks for (`run --link-timeout-ms`).
    #[arg(long = "link-timeout-ms", value_name = "MS")]
    pub link_timeout_ms: Option<u32>,
    /// Authenticate every frame with the key in this file: 64 hex digits (32 random bytes,
    /// e.g. `openssl rand -hex 32 > link.key`), the same file on both ends (an end with a key
    /// refuses a peer without one, and the reverse). See docs/wire-protocol.md, "Keys".
    #[arg(long = "key-file", value_name = "PATH")]
    pub key_file: Option<std::path::PathBuf>,
}

/// `haptic device` options.
#[derive(Clone, Debug, Args)]
#[command(allow_negative_numbers = true)]
#[command(group(clap::ArgGroup::new("link").required(true).args(["udp", "serial"])))]
pub struct DeviceArgs {
    /// Wait for the host on this UDP address (default bind 127.0.0.1).
    #[arg(long, value_name = "ADDR")]
    pub udp: Option<std::net::SocketAddr>,
    /// Wait for the host on this serial port; `pty` makes a pseudo-terminal and prints the
    /// path the host opens.
    #[arg(long, value_name = "PATH|pty")]
    pub serial: Option<String>,
    /// Run once, then exit (0 if the run finished, 1 if it stopped on a fault).
    #[arg(long)]
    pub once: bool,
    /// The longest link timeout a host's hello may ask for, ms (1 to 60 000): a host that
    /// vanishes leaves the motor on for at most this long. Default 1000.
    #[arg(long = "max-link-timeout-ms", value_name = "MS", default_value_t = 1000)]
    pub max_link_timeout_ms: u32,
    /// Authenticate every frame with the key in this file: 64 hex digits (32 random bytes,
    /// e.g. `openssl rand -hex 32 > link.key`), the same file on both ends (an end with a key
    /// refuses a peer without one, and the reverse). See docs/wire-protocol.md, "Keys".
    #[arg(long = "key-file", value_name = "PATH")]
    pub key_file: Option<std::path::PathBuf>,
    /// `SCHED_FIFO` priority of the device's control loop, 1–99, memory locked (0: the
    /// default scheduler). Default 80; refused without root or `CAP_SYS_NICE`, and said so.
    #[arg(long = "rt-priority", value_name = "0-99")]
    pub rt_priority: Option<u8>,
    /// Pin the control loop to this CPU: an index, `auto` (the last CPU, when there are two
    /// or more) or `none`. Default auto.
    #[arg(long, value_name = "auto|none|INDEX")]
    pub cpu: Option<haptic_lab::scenario::CpuChoice>,
    /// The control period the device's timer runs at (a host asking for another is refused).
    #[command(flatten)]
    pub rates: RateArgs,
    /// The simulated handle and hand (`--config`, `--scenario`), its faults, the haptic
    /// side's options.
    #[command(flatten)]
    pub common: ScenarioArgs,
}

impl DeviceArgs {
    /// The scenario of the simulated device.
    ///
    /// # Errors
    /// [`ConfigFileError`] if the config file is unreadable or invalid.
    pub fn scenario(&self) -> Result<Scenario, ConfigFileError> {
        let mut s = self.common.scenario()?;
        self.rates.apply(&mut s);
        s.realtime = true;
        set(&mut s.rt_priority, self.rt_priority);
        set(&mut s.cpu, self.cpu);
        Ok(s)
    }
}

/// The device a run drives: `sim` (the simulated handle, in this process), or a device at
/// the other end of a wire (`udp:ADDR`, `serial:PATH`; see `haptic device`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    /// The simulated handle.
    Sim,
    /// A device on a wire.
    Remote(haptic_lab::remote::Peer),
}

impl std::str::FromStr for BackendChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "sim" {
            Ok(Self::Sim)
        } else {
            s.parse().map(Self::Remote).map_err(|e| format!("{e} (or sim)"))
        }
    }
}

/// `haptic analyze` subcommands.
#[derive(Debug, Subcommand)]
pub enum AnalyzeCommand {
    /// sup λ_max(S*S) of the rate transitions' scattering matrix (paper Fig. 2, Appendix);
    /// `--plot` draws Fig. 2, `--csv` writes ω and λ_max of both paths.
    Scattering(ScatteringArgs),
    /// Most negative energy the rate-transition block absorbs, under random and adversarial input.
    Energy(EnergyArgs),
    /// The impedance each scheme renders at the handle, against the commanded wall;
    /// `--plot` draws |Z| and its phase against frequency.
    Impedance(Box<ImpedanceArgs>),
}

/// `haptic sweep` subcommands.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Classify runs over a grid of b, n and T.
    Stability(StabilityArgs),
    /// The stiffest stable wall for each wall damping (Colgate & Brown's Z-width).
    Zwidth(ZwidthArgs),
    /// What the hand feels over velocity estimators, drift compensations and b: felt
    /// stiffness against torque ripple; `--plot` draws the trade-off.
    Rendering(RenderingArgs),
    /// Every scheme over wall stiffness, rate ratio, delay and loss: felt stiffness, ripple,
    /// force spikes, free-space drag and the lowest true energy; `--markdown` writes the
    /// table, `--plot` draws felt stiffness against the spikes.
    Shootout(ShootoutArgs),
}

/// `haptic analyze scattering` options.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ScatteringArgs {
    /// Which variables pass the rate transitions.
    #[arg(long, value_parser = variables_parser())]
    pub variables: Block,
    /// Rate ratio n.
    #[arg(long, default_value_t = 50)]
    pub n: u32,
    /// Control period T, s.
    #[arg(long, allow_hyphen_values = true, default_value_t = 1e-3)]
    pub period: f64,
    /// Wave impedance b, N·m·s/rad (`--variables wave` only) [default: 1.5].
    #[arg(long, allow_hyphen_values = true)]
    pub b: Option<f64>,
    /// Which map: the paper's lifted model (eqs. 5, 23), or the downsampler and hold as the
    /// schemes implement them (`--downsample`).
    #[arg(long, value_enum, default_value = "paper")]
    pub model: ModelArg,
    /// Downsampling rule of the implemented map (`--model implemented` only) [default: mean].
    #[arg(long, value_parser = downsample_parser())]
    pub downsample: Option<DownsampleRule>,
    /// Frequencies evaluated, evenly spaced on (0, ω_max]; the supremum is refined between
    /// them.
    #[arg(long, default_value_t = 2000)]
    pub points: usize,
    /// Highest frequency, rad/s (default: the slow Nyquist frequency π/T_ve = π/(nT), below
    /// the first pole of the power map; up to π/T the power map is unbounded).
    #[arg(long, allow_hyphen_values = true)]
    pub omega_max: Option<f64>,
    /// Skip the dense cross-check (done by default for n <= 64).
    #[arg(long)]
    pub no_dense: bool,
    /// CSV, figure and JSON.
    #[command(flatten)]
    pub report: Report,
}

impl ScatteringArgs {
    /// The wave impedance, N·m·s/rad: `--b`, else 1.5 (the paper's).
    #[must_use]
    pub fn b(&self) -> f64 {
        self.b.unwrap_or(1.5)
    }
}

/// What an analysis writes besides its readable summary.
#[derive(Debug, Args)]
pub struct Report {
    /// Write the results as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Draw the results, `.png` or `.svg`.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Print one JSON object instead of the readable summary.
    #[arg(long)]
    pub json: bool,
}

/// Which map of the rate transitions `analyze scattering` evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// The paper's lifted model: every sample delayed to the period's start (P).
    Paper,
    /// The downsampler and hold as the schemes run them.
    Implemented,
}

/// `haptic analyze energy` options.
#[derive(Debug, Args)]
pub struct EnergyArgs {
    /// Downsampling rule [default: mean and first, each audited].
    #[arg(long, value_parser = downsample_parser())]
    pub downsample: Option<DownsampleRule>,
    /// Rate ratio n.
    #[arg(long, default_value_t = 50)]
    pub n: u32,
    /// Random input sequences per block and rule.
    #[arg(long, default_value_t = 1000)]
    pub trials: usize,
    /// Seed of the random inputs.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `haptic analyze impedance` options.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ImpedanceArgs {
    /// Schemes to measure (comma-separated).
    #[arg(long, value_parser = scheme_parser(), value_delimiter = ',', default_value = "wave,conventional,single-rate")]
    pub scheme: Vec<SchemeKind>,
    /// Frequencies of the hand's push, Hz: F or LO:HI:COUNT (log-spaced).
    #[arg(long, allow_hyphen_values = true, value_name = "F|LO:HI:COUNT", default_value = "0.5:30:12")]
    pub frequencies: String,
    /// Mean push into the wall, N·m.
    #[arg(long = "offset-nm", allow_hyphen_values = true, default_value_t = 0.5)]
    pub offset_nm: f64,
    /// Amplitude of the sinusoidal push, N·m.
    #[arg(long = "amplitude-nm", allow_hyphen_values = true, default_value_t = 0.2)]
    pub amplitude_nm: f64,
    /// Time the contact settles before the measurement, s.
    #[arg(long = "settle-s", allow_hyphen_values = true, default_value_t = 3.0)]
    pub settle_s: f64,
    /// Whole periods measured (at least one second's worth).
    #[arg(long, default_value_t = 10)]
    pub cycles: u32,
    /// The wall.
    #[command(flatten)]
    pub wall: WallArgs,
    /// Impedance, rate ratio and period.
    #[command(flatten)]
    pub rates: RateArgs,
    /// The parameters every simulating command shares (`--duration` is set per frequency).
    #[command(flatten)]
    pub common: ScenarioArgs,
    /// CSV, figure and JSON.
    #[command(flatten)]
    pub report: Report,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Where a sweep writes, and how it runs.
#[derive(Debug, Args)]
pub struct SweepOutput {
    /// The results, as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// A figure, `.png` or `.svg`.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Print the results as JSON too.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// What a sweep of one scheme and wall shares: the scheme and the wall, every simulating
/// parameter, and where it writes.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    /// Scheme and wall.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The parameters every simulating command shares.
    #[command(flatten)]
    pub common: ScenarioArgs,
    /// Output and threads.
    #[command(flatten)]
    pub output: SweepOutput,
}

/// `haptic sweep stability` options.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct StabilityArgs {
    /// Wave impedance: B or LO:HI:COUNT.
    #[arg(long, allow_hyphen_values = true, value_name = "B|LO:HI:COUNT")]
    pub b: Option<String>,
    /// Rate ratio: N or LO:HI:COUNT (integers).
    #[arg(long, allow_hyphen_values = true, value_name = "N|LO:HI:COUNT")]
    pub n: Option<String>,
    /// Control period, s: T or LO:HI:COUNT.
    #[arg(long, allow_hyphen_values = true, value_name = "T|LO:HI:COUNT")]
    pub period: Option<String>,
    /// A map of a multi-axis device instead (`pantograph`, `cartesian`; or a multi-axis
    /// `--config`): `--b` in N·s/m, `--stiffness` in N/m (docs/multi-axis.md).
    #[arg(long, value_parser = device_parser())]
    pub device: Option<SpaceDevice>,
    /// With `--device`: where the wave transform runs, `task` or `joint`.
    #[arg(long, value_parser = space_parser())]
    pub space: Option<Space>,
    /// Scheme, wall, every shared parameter, output and threads.
    #[command(flatten)]
    pub sweep: SweepArgs,
}

/// `haptic sweep zwidth` options.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ZwidthArgs {
    /// The Z-width of a multi-axis device instead (`pantograph`, `cartesian`; or a multi-axis
    /// `--config`): stiffness in N/m, damping in N·s/m, the wave scheme only.
    #[arg(long, value_parser = device_parser())]
    pub device: Option<SpaceDevice>,
    /// With `--device`: where the wave transform runs, `task` or `joint`.
    #[arg(long, value_parser = space_parser())]
    pub space: Option<Space>,
    /// Schemes to compare (comma-separated).
    #[arg(long, value_parser = scheme_parser(), value_delimiter = ',', default_value = "wave")]
    pub scheme: Vec<SchemeKind>,
    /// Where the VE evaluates its spring (comma-separated): the schemes compare on equal
    /// discretization, and both are reported.
    #[arg(
        long = "ve-integration",
        value_parser = integration_parser(),
        value_delimiter = ',',
        default_value = "implicit,explicit"
    )]
    pub ve_integration: Vec<Integration>,
    /// Wall damping values, N·m·s/rad: D or LO:HI:COUNT.
    #[arg(
        long = "wall-damping",
        allow_hyphen_values = true,
        value_name = "D|LO:HI:COUNT",
        default_value = "0:2:9"
    )]
    pub wall_damping: String,
    /// Lowest stiffness searched, N·m/rad (default: 10; softer walls take longer than a run
    /// to settle); with `--device`, N/m (default: 100; softer ones let the hand through).
    #[arg(long, allow_hyphen_values = true)]
    pub min_stiffness: Option<f64>,
    /// Highest stiffness searched, N·m/rad (default: 10 000); with `--device`, N/m (default:
    /// 100 000).
    #[arg(long, allow_hyphen_values = true)]
    pub max_stiffness: Option<f64>,
    /// Impedance, rate ratio and period.
    #[command(flatten)]
    pub rates: RateArgs,
    /// The parameters every simulating command shares.
    #[command(flatten)]
    pub common: ScenarioArgs,
    /// Output and threads.
    #[command(flatten)]
    pub output: SweepOutput,
}

/// `haptic sweep rendering` options.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct RenderingArgs {
    /// Velocity estimators to compare (comma-separated; replaces `--velocity`).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "LIST",
        default_value = "backward,lowpass:10,lowpass:20,lowpass:50,foaw:32"
    )]
    pub estimators: Vec<haptic_lab::render::VelocityChoice>,
    /// Drift compensations to compare (comma-separated; replaces `--drift-compensation`).
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub compensations: Vec<haptic_lab::render::DriftChoice>,
    /// Wave impedance: B or LO:HI:COUNT.
    #[arg(long, allow_hyphen_values = true, value_name = "B|LO:HI:COUNT")]
    pub b: Option<String>,
    /// The trade-off on a multi-axis device instead (`pantograph`, `cartesian`; or a
    /// multi-axis `--config`): `--b` in N·s/m, felt stiffness in N/m, ripple in N.
    #[arg(long, value_parser = device_parser())]
    pub device: Option<SpaceDevice>,
    /// With `--device`: where the wave transform runs, `task` or `joint`.
    #[arg(long, value_parser = space_parser())]
    pub space: Option<Space>,
    /// Scheme, wall, every shared parameter, output and threads.
    #[command(flatten)]
    pub sweep: SweepArgs,
}

/// The drift compensations a rendering sweep of a wave scheme compares unless told.
pub const DEFAULT_COMPENSATIONS: &str =
    "off,tank:0.05:0.02,tank:0.1:0.02,tank:0.15:0.02,tank:0.3:0.02,tank:1:0.02";

impl RenderingArgs {
    /// The drift compensations to compare: those given, else [`DEFAULT_COMPENSATIONS`] for a
    /// scheme with the wave VE (`wave_ve`) and `off` alone for the others.
    ///
    /// # Errors
    /// A one-line message for a compensation given to a scheme without the wave VE.
    pub fn compensations(&self, scheme: SchemeKind) -> Result<Vec<haptic_lab::render::DriftChoice>, String> {
        let off = haptic_lab::render::DriftChoice(haptic_driver::drift::DriftCompensation::Off);
        match (self.compensations.as_slice(), scheme.is_wave()) {
            ([], true) => DEFAULT_COMPENSATIONS.split(',').map(str::parse).collect(),
            ([], false) => Ok(vec![off]),
            (given, false) if given.iter().any(|c| *c != off) => Err(format!(
                "--compensations: a drift compensation is the wave VE's, and the scheme is {scheme} (give --compensations off)"
            )),
            (given, _) => Ok(given.to_vec()),
        }
    }
}

/// `haptic sweep shootout` options.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ShootoutArgs {
    /// Schemes to compare (comma-separated; replaces `--scheme`).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "LIST",
        value_parser = scheme_parser(),
        default_value = "wave,wave-filter-bank,conventional,single-rate,tdpa,eba,pspm,model-mediated"
    )]
    pub schemes: Vec<SchemeKind>,
    /// Wall stiffnesses K, N·m/rad (comma-separated; replaces `--stiffness`).
    #[arg(long, value_delimiter = ',', value_name = "LIST", default_value = "100,1000,10000")]
    pub stiffnesses: Vec<f64>,
    /// Rate ratios n (comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "LIST", default_value = "10,50,100")]
    pub ratios: Vec<u32>,
    /// One-way delays, ms (comma-separated; replaces `--delay-ms`).
    #[arg(long = "delays-ms", value_delimiter = ',', value_name = "LIST", default_value = "0,100")]
    pub delays_ms: Vec<f64>,
    /// Loss probabilities, each way (comma-separated; replaces `--loss`).
    #[arg(long, value_delimiter = ',', value_name = "LIST", default_value = "0,0.05,0.2")]
    pub losses: Vec<f64>,
    /// The table as Markdown, one row a scheme and condition.
    #[arg(long, value_name = "FILE.md")]
    pub markdown: Option<PathBuf>,
    /// Wall, every shared parameter (`--damping`: the power-path schemes' damper, default
    /// 2 N·m·s/rad, the paper's comparison), output and threads.
    #[command(flatten)]
    pub sweep: SweepArgs,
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

/// Takes one of `all` by its name, through its `FromStr`: clap lists each name with its
/// `help`, in `--help` and in the error for any other value.
fn choice<T>(
    all: &'static [T],
    name: fn(T) -> &'static str,
    help: fn(T) -> &'static str,
) -> impl TypedValueParser<Value = T>
where
    T: Copy + Send + Sync + FromStr + 'static,
{
    PossibleValuesParser::new(all.iter().map(move |&value| PossibleValue::new(name(value)).help(help(value))))
        .map(|given: String| {
            given.parse::<T>().unwrap_or_else(|_| unreachable!("{given} is a possible value"))
        })
}

/// A control scheme (`--scheme`), by its [`SchemeKind::name`].
fn scheme_parser() -> impl TypedValueParser<Value = SchemeKind> {
    choice(&SchemeKind::ALL, SchemeKind::name, |kind| {
        match kind {
        SchemeKind::Wave => "The multirate wave transform",
        SchemeKind::Conventional => "Power variables through the rate transitions, plus a controller damper",
        SchemeKind::SingleRate => "VE updated every control period: the ideal reference",
        SchemeKind::Tdpa => {
            "The conventional scheme under a passivity observer and controller (Hannaford & Ryu)"
        }
        SchemeKind::Eba => {
            "The conventional scheme's force through the energy-bounding algorithm (Kim & Ryu)"
        }
        SchemeKind::Pspm => {
            "The conventional scheme's force through passive set-position modulation (Lee & Huang)"
        }
        SchemeKind::WaveFilterBank => {
            "The wave scheme, its low band to the VE and its high band to a local model (Yasrebi & Constantinescu)"
        }
        SchemeKind::ModelMediated => {
            "The VE's contact sent as a model and rendered at the haptic rate, moved as an energy reservoir allows"
        }
    }
    })
}

/// A multi-axis device (`--device`), by its [`SpaceDevice::name`].
fn device_parser() -> impl TypedValueParser<Value = SpaceDevice> {
    choice(&SpaceDevice::ALL, SpaceDevice::name, |device| match device {
        SpaceDevice::Pantograph => "A 2-DOF five-bar pantograph (Haply-2DIY-like)",
        SpaceDevice::Cartesian => "A 3-DOF Cartesian device",
    })
}

/// Where the multi-axis transform runs (`--space`), by its [`Space::name`].
fn space_parser() -> impl TypedValueParser<Value = Space> {
    choice(&Space::ALL, Space::name, |space| match space {
        Space::Task => "In task space, through the device's Jacobian",
        Space::Joint => "Per joint, the environment met through the Jacobian at the VE",
    })
}

/// A downsampling rule (`--downsample`), by its [`DownsampleRule::name`].
fn downsample_parser() -> impl TypedValueParser<Value = DownsampleRule> {
    choice(&DownsampleRule::ALL, DownsampleRule::name, |rule| match rule {
        DownsampleRule::First => "The first sample of each VE period (the paper's)",
        DownsampleRule::Mean => "The mean over the VE period (passive)",
        DownsampleRule::Lowpass => "A low-pass at f_ve/4 before the drop (anti-aliasing; passive)",
    })
}

/// Where the VE evaluates its spring (`--ve-integration`), by its [`Integration::name`].
fn integration_parser() -> impl TypedValueParser<Value = Integration> {
    choice(&Integration::ALL, Integration::name, |integration| match integration {
        Integration::Implicit => "At the end of the VE step (backward Euler: dissipates)",
        Integration::Explicit => "At the start of the VE step (forward Euler: generates)",
    })
}

/// The variables of the rate transitions (`analyze scattering --variables`), by its
/// [`Block::name`].
fn variables_parser() -> impl TypedValueParser<Value = Block> {
    choice(&Block::ALL, Block::name, |block| match block {
        Block::Power => "Velocity and force (the conventional scheme)",
        Block::Wave => "Wave variables (the multirate wave transform)",
    })
}

/// A built-in experiment (`--scenario`), by its [`Preset::name`].
fn preset_parser() -> impl TypedValueParser<Value = Preset> {
    choice(&Preset::ALL, Preset::name, |preset| match preset {
        Preset::PaperWall => {
            "The paper's Sec. V: a constant 0.5 N·m push into the wall from 0.2 rad outside it"
        }
        Preset::PushRelease => "Ramp the push up over 0.5 s, hold 2 s, release over 0.5 s, then let go",
        Preset::FreeSpace => "Move at a constant 0.5 rad/s away from the wall (transparency: the drag felt)",
    })
}

/// Parameters every simulating command shares. Each overrides the same parameter of
/// `--config`.
#[derive(Clone, Debug, Args, Default)]
#[command(allow_negative_numbers = true)]
pub struct ScenarioArgs {
    /// Built-in experiment.
    #[arg(long, value_parser = preset_parser())]
    pub scenario: Option<Preset>,
    /// Controller damper B of the power-variable schemes (conventional, tdpa, eba, pspm),
    /// N·m·s/rad.
    #[arg(long, allow_hyphen_values = true)]
    pub damping: Option<f64>,
    /// Downsampling rule on u (wave) or velocity (conventional).
    #[arg(long, value_parser = downsample_parser())]
    pub downsample: Option<DownsampleRule>,
    /// The device's physical damping the energy bounds of eba and pspm count on, N·m·s/rad.
    #[arg(long = "device-damping", allow_hyphen_values = true)]
    pub device_damping: Option<f64>,
    /// The coupling spring of pspm, N·m/rad [default: the wall's stiffness].
    #[arg(long, allow_hyphen_values = true)]
    pub coupling: Option<f64>,
    /// The largest damping of tdpa's passivity controller, N·m·s/rad [default: uncapped].
    #[arg(long = "max-pc-damping", allow_hyphen_values = true)]
    pub max_pc_damping: Option<f64>,
    /// The spring of wave-filter-bank's local model, N·m/rad [default: 100, whatever the wall].
    #[arg(long = "local-stiffness", allow_hyphen_values = true)]
    pub local_stiffness: Option<f64>,
    /// The damper of wave-filter-bank's local model, N·m·s/rad [default: 0.5].
    #[arg(long = "local-damping", allow_hyphen_values = true)]
    pub local_damping: Option<f64>,
    /// Duration, s.
    #[arg(long, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Seed of everything random: the encoder's noise and the link's losses.
    #[arg(long)]
    pub seed: Option<u64>,
    /// TOML file with every parameter (see `examples/paper-wall.toml`).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// One-way delay on the link between haptic side and VE, each direction, ms.
    #[arg(long = "delay-ms", allow_hyphen_values = true)]
    pub delay_ms: Option<f64>,
    /// Probability that a message on the link is lost (seeded).
    #[arg(long, allow_hyphen_values = true)]
    pub loss: Option<f64>,
    /// Inject a fault: `encoder@SECONDS`, `motor@SECONDS` or `nan-ve@SECONDS` (repeatable).
    #[arg(long = "inject-fault", value_name = "KIND@SECONDS")]
    pub inject_fault: Vec<haptic_lab::scenario::Fault>,
    /// Velocity watchdog, rad/s: beyond it the run stops safely.
    #[arg(long, allow_hyphen_values = true, value_name = "RAD_S")]
    pub watchdog: Option<f64>,
    /// The haptic side's velocity estimator: `backward` (the paper's), `lowpass:HZ`, or
    /// `foaw[:WINDOW[:NOISE_RAD]]` (adaptive window; default 32 periods, one encoder count).
    #[arg(long, value_name = "backward|lowpass:HZ|foaw[:W[:D]]")]
    pub velocity: Option<haptic_lab::render::VelocityChoice>,
    /// The wave VE's drift compensation: `off` (the paper's) or `tank[:GAIN[:CAPACITY_J]]`
    /// (the VE pulled to the handle, paid from an energy tank; default 0.15 and 0.02 J).
    #[arg(long = "drift-compensation", value_name = "off|tank[:GAIN[:CAPACITY_J]]")]
    pub drift_compensation: Option<haptic_lab::render::DriftChoice>,
    /// The virtual environment and its parameters.
    #[command(flatten)]
    pub ve: VeArgs,
}

/// `--ve NAME` and each environment's parameters as flags. A flag of another environment
/// than the one selected is refused, naming both.
#[derive(Clone, Debug, Args, Default)]
#[command(allow_negative_numbers = true)]
pub struct VeArgs {
    /// The virtual environment: wall (the paper's), detents, block, friction, spring,
    /// rapier-boxes; with `--device pantograph|cartesian`: wall, sphere, fixture, and boxes
    /// (a rapier2d table top on the pantograph, a rapier3d floor on the Cartesian device).
    #[arg(long = "ve", allow_hyphen_values = true, value_name = "NAME", value_parser = parse_name)]
    pub ve: Option<String>,
    /// Detents per revolution (--ve detents).
    #[arg(long)]
    pub detents: Option<u32>,
    /// Peak detent torque, N·m (--ve detents).
    #[arg(long = "detent-torque", allow_hyphen_values = true)]
    pub detent_torque: Option<f64>,
    /// The block's inertia about the pivot, kg·m² (--ve block).
    #[arg(long = "block-mass", allow_hyphen_values = true)]
    pub block_mass: Option<f64>,
    /// The block's spring to its rest angle, N·m/rad (--ve block).
    #[arg(long = "block-spring", allow_hyphen_values = true)]
    pub block_spring: Option<f64>,
    /// The block's Coulomb friction, N·m (--ve block).
    #[arg(long = "block-coulomb", allow_hyphen_values = true)]
    pub block_coulomb: Option<f64>,
    /// Viscous friction of the field, N·m·s/rad (--ve friction).
    #[arg(long, allow_hyphen_values = true)]
    pub viscous: Option<f64>,
    /// Coulomb friction of the field, N·m (--ve friction).
    #[arg(long, allow_hyphen_values = true)]
    pub coulomb: Option<f64>,
    /// The spring's set point, rad (--ve spring).
    #[arg(long = "set-point", allow_hyphen_values = true)]
    pub set_point: Option<f64>,
    /// The spring's stiffness, N·m/rad (--ve spring).
    #[arg(long = "spring-stiffness", allow_hyphen_values = true)]
    pub spring_stiffness: Option<f64>,
    /// Boxes in the rapier world (--ve rapier-boxes; with --device pantograph|cartesian,
    /// --ve boxes: the row on the table or the floor).
    #[arg(long)]
    pub boxes: Option<u32>,
}

fn parse_name(name: &str) -> Result<String, String> {
    match name.parse::<SpaceVe>() {
        Ok(_) => Ok(name.to_owned()),
        Err(_) => VeParams::named(name).map(|_| name.to_owned()),
    }
}

impl VeArgs {
    /// Whether `--ve` or any environment's flag was given.
    #[must_use]
    pub fn given(&self) -> bool {
        self.ve.is_some() || self.environment_flag().is_some()
    }

    /// The first flag of a one-axis environment given (`--detents`, ...), without its `--`.
    #[must_use]
    pub fn environment_flag(&self) -> Option<&'static str> {
        [
            ("detents", self.detents.is_some()),
            ("detent-torque", self.detent_torque.is_some()),
            ("block-mass", self.block_mass.is_some()),
            ("block-spring", self.block_spring.is_some()),
            ("block-coulomb", self.block_coulomb.is_some()),
            ("viscous", self.viscous.is_some()),
            ("coulomb", self.coulomb.is_some()),
            ("set-point", self.set_point.is_some()),
            ("spring-stiffness", self.spring_stiffness.is_some()),
            ("boxes", self.boxes.is_some()),
        ]
        .into_iter()
        .find_map(|(flag, given)| given.then_some(flag))
    }

    /// Applies `--ve` (keeping the scenario's parameters if it names the same environment),
    /// then every parameter flag given.
    ///
    /// # Errors
    /// A one-line message for a flag that belongs to another environment.
    pub fn apply(&self, ve: &mut VeParams) -> Result<(), String> {
        if let Some(name) = &self.ve {
            if ve.name() != name {
                *ve = VeParams::named(name)?;
            }
        }
        let current = ve.name();
        let wrong = |flag: &str, owner: &str| {
            Err(format!("--{flag} applies to --ve {owner}, and the environment is {current}"))
        };
        macro_rules! flag {
            ($value:expr, $flag:literal, $variant:ident, $owner:literal, |$p:ident, $v:ident| $set:expr) => {
                if let Some($v) = $value {
                    match ve {
                        VeParams::$variant($p) => $set,
                        _ => return wrong($flag, $owner),
                    }
                }
            };
        }
        flag!(self.detents, "detents", Detents, "detents", |p, v| p.count = v);
        flag!(self.detent_torque, "detent-torque", Detents, "detents", |p, v| p.torque_nm = v);
        flag!(self.block_mass, "block-mass", Block, "block", |p, v| p.mass_kg_m2 = v);
        flag!(self.block_spring, "block-spring", Block, "block", |p, v| p.spring_nm_per_rad = v);
        flag!(self.block_coulomb, "block-coulomb", Block, "block", |p, v| p.coulomb_nm = v);
        flag!(self.viscous, "viscous", Friction, "friction", |p, v| p.viscous_nms_per_rad = v);
        flag!(self.coulomb, "coulomb", Friction, "friction", |p, v| p.coulomb_nm = v);
        flag!(self.set_point, "set-point", Spring, "spring", |p, v| p.set_point_rad = v);
        flag!(self.spring_stiffness, "spring-stiffness", Spring, "spring", |p, v| p.stiffness_nm_per_rad = v);
        flag!(self.boxes, "boxes", RapierBoxes, "rapier-boxes", |p, v| p.boxes = v);
        Ok(())
    }
}

/// The scheme and the wall, for commands that run one of each.
#[derive(Clone, Debug, Args, Default)]
#[command(allow_negative_numbers = true)]
pub struct ModelArgs {
    /// Control scheme.
    #[arg(long, value_parser = scheme_parser())]
    pub scheme: Option<SchemeKind>,
    /// The wall.
    #[command(flatten)]
    pub wall: WallArgs,
}

impl ModelArgs {
    /// Applies every flag given to `scenario`.
    pub fn apply(&self, scenario: &mut Scenario) {
        set(&mut scenario.scheme, self.scheme);
        self.wall.apply(scenario);
    }
}

/// The wall and how the VE integrates it.
#[derive(Clone, Debug, Args, Default)]
#[command(allow_negative_numbers = true)]
pub struct WallArgs {
    /// Wall stiffness K, N·m/rad.
    #[arg(long, allow_hyphen_values = true)]
    pub stiffness: Option<f64>,
    /// Wall damping D, N·m·s/rad.
    #[arg(long = "wall-damping", allow_hyphen_values = true)]
    pub wall_damping: Option<f64>,
    /// Where the VE evaluates its spring (default: implicit for wave, explicit otherwise).
    #[arg(long = "ve-integration", value_parser = integration_parser())]
    pub ve_integration: Option<Integration>,
}

impl WallArgs {
    /// Refuses a wall flag for an environment that has no use for it (only the wall and the
    /// block, whose contact is the wall's, take `[wall]`'s stiffness and damping; friction,
    /// without a spring, no `--ve-integration`).
    ///
    /// # Errors
    /// A one-line message naming the flag and the environment.
    pub fn check_applies(&self, ve: &VeParams) -> Result<(), String> {
        if self.ve_integration.is_some() && matches!(ve, VeParams::Friction(_)) {
            return Err("--ve-integration says where an environment evaluates its spring, and friction has \
                        none (its force is the same under either)"
                .to_owned());
        }
        let given = [("stiffness", self.stiffness.is_some()), ("wall-damping", self.wall_damping.is_some())];
        match given.iter().find(|(_, given)| *given) {
            Some((flag, _)) if !matches!(ve, VeParams::Wall | VeParams::Block(_)) => Err(format!(
                "--{flag} applies to --ve wall and --ve block, and the environment is {}",
                ve.name()
            )),
            _ => Ok(()),
        }
    }

    /// Applies every flag given to `scenario`.
    pub fn apply(&self, scenario: &mut Scenario) {
        set(&mut scenario.wall.stiffness_nm_per_rad, self.stiffness);
        set(&mut scenario.wall.damping_nms_per_rad, self.wall_damping);
        if let Some(integration) = self.ve_integration {
            scenario.ve_integration = Some(integration);
        }
    }
}

/// The wave impedance, rate ratio and control period, as single values.
#[derive(Clone, Debug, Args, Default)]
#[command(allow_negative_numbers = true)]
pub struct RateArgs {
    /// Wave impedance b, N·m·s/rad (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub b: Option<f64>,
    /// Rate ratio n = T_ve / T (integer >= 1).
    #[arg(long)]
    pub n: Option<u32>,
    /// Control period T, s.
    #[arg(long, allow_hyphen_values = true)]
    pub period: Option<f64>,
}

impl RateArgs {
    /// Applies every flag given to `scenario`.
    pub fn apply(&self, scenario: &mut Scenario) {
        set(&mut scenario.b, self.b);
        set(&mut scenario.n, self.n);
        set(&mut scenario.period_s, self.period);
    }
}

/// `haptic run` options. Every option overrides the same parameter of `--config`.
#[derive(Clone, Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// A multi-axis simulated device instead of the 1-DOF handle: `pantograph` (a 2-DOF
    /// five-bar, Haply-2DIY-like) or `cartesian` (3-DOF), the wave scheme in task space; with
    /// `--ve wall|sphere|fixture|boxes`, `--b` in N·s/m and `--stiffness` in N/m (docs/multi-axis.md).
    #[arg(long, value_parser = device_parser())]
    pub device: Option<SpaceDevice>,
    /// With `--device`: where the wave transform runs, `task` or `joint` (per
    /// joint, at the joint impedance that is `--b` in task space at the start pose).
    #[arg(long, value_parser = space_parser())]
    pub space: Option<Space>,
    /// With `--device` and `--ve wall|sphere`: the coefficient of Coulomb friction along the
    /// surface (default 0, frictionless); with `--ve boxes`, of every contact on the table or
    /// the floor (default 0.3).
    #[arg(long = "surface-friction", value_name = "MU", allow_hyphen_values = true)]
    pub surface_friction: Option<f64>,
    /// With `--device`: after the push, the hand's reference slides this far along the
    /// surface (across the push on a wall or sphere, along the fixture's line), m; the
    /// summary reports the drag the hand felt (default 0, no slide).
    #[arg(long = "slide", value_name = "M", allow_hyphen_values = true)]
    pub slide_m: Option<f64>,
    /// With `--device`: the joint angles the device starts at, rad, comma-separated, as many
    /// as it has joints (default its home pose); a start outside the workspace or near a
    /// singular pose is refused, naming it.
    #[arg(
        long = "start-rad",
        value_name = "Q1,Q2[,Q3]",
        value_delimiter = ',',
        allow_hyphen_values = true,
        num_args = 1
    )]
    pub start_rad: Option<Vec<f64>>,
    /// The device to drive: `sim`, or a device on a wire, `udp:ADDR` or `serial:PATH`
    /// (see `haptic device`); the VE and the recording stay here.
    #[arg(long, value_name = "sim|udp:ADDR|serial:PATH")]
    pub backend: Option<BackendChoice>,
    /// Run the haptic half here (simulated handle or multi-axis device, real time) against
    /// the VE half at `udp:ADDR` (`haptic serve-ve`, or any program speaking the wire
    /// protocol).
    #[arg(long = "ve-at", value_name = "udp:ADDR")]
    pub ve_at: Option<haptic_lab::remote::Peer>,
    /// With `--ve-at` or a wire backend: the run stops (motor disabled) when no valid frame
    /// arrived for this long, ms (1 to 60 000). Default 500, or four VE periods if longer.
    #[arg(long = "link-timeout-ms", value_name = "MS")]
    pub link_timeout_ms: Option<u32>,
    /// With a wire backend: the device streams one step's telemetry in this many (1: all).
    /// Default: every step over UDP or a pseudo-terminal; over a serial port, as many as
    /// half its bit rate carries (said on stderr and in the recording).
    #[arg(long = "telemetry-every", value_name = "STEPS")]
    pub telemetry_every: Option<u32>,
    /// With `--ve-at` or a wire backend: authenticate every frame with the key in this file: 64 hex digits (32 random bytes,
    /// e.g. `openssl rand -hex 32 > link.key`), the same file on both ends (an end with a key
    /// refuses a peer without one, and the reverse). See docs/wire-protocol.md, "Keys".
    #[arg(long = "key-file", value_name = "PATH")]
    pub key_file: Option<std::path::PathBuf>,
    /// Scheme and wall.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Impedance, rate ratio and period.
    #[command(flatten)]
    pub rates: RateArgs,
    /// The parameters every simulating command shares.
    #[command(flatten)]
    pub common: ScenarioArgs,
    /// Print one JSON object instead of the readable summary.
    #[arg(long)]
    pub json: bool,
    /// Run in wall-clock time: haptic loop, VE and writer on their own threads.
    #[arg(long)]
    pub realtime: bool,
    /// Emulated cost of each VE update in real time (heavy physics), ms.
    #[arg(long = "ve-cost-ms", allow_hyphen_values = true)]
    pub ve_cost_ms: Option<f64>,
    /// `SCHED_FIFO` priority of the haptic thread in real time, 1–99, memory locked (0: the
    /// default scheduler). Default 80; refused without root or `CAP_SYS_NICE`, and said so.
    #[arg(long = "rt-priority", value_name = "0-99")]
    pub rt_priority: Option<u8>,
    /// Pin the haptic thread to this CPU in real time: an index, `auto` (the last CPU, when
    /// there are two or more) or `none`. Default auto.
    #[arg(long, value_name = "auto|none|INDEX")]
    pub cpu: Option<haptic_lab::scenario::CpuChoice>,
    /// Where to record the run (MCAP).
    #[arg(long, value_name = "PATH")]
    pub out: Option<PathBuf>,
    /// Do not record.
    #[arg(long)]
    pub no_record: bool,
    /// How the recording's messages are encoded: `json` (readable as text by any tool) or
    /// `protobuf` (written several times faster, read faster by Foxglove); every command
    /// that reads a recording takes both. The live view is always JSON.
    #[arg(long, value_name = "json|protobuf")]
    pub encoding: Option<haptic_logger::writer::Encoding>,
    /// Serve the run live to Foxglove (WebSocket, the recording's topics and schemas) on
    /// ADDR; with `--realtime`. Another address than the default is explicit.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = haptic_live::DEFAULT_ADDRESS)]
    pub live: Option<std::net::SocketAddr>,
    /// Rate of the per-step channels in the live view, Hz (`/ve`, `/events`, `/tf`, the scene
    /// go out as they come).
    #[arg(long = "live-rate", allow_hyphen_values = true, value_name = "HZ")]
    pub live_rate: Option<f64>,
}

/// Where a run is recorded without `--out`.
pub const DEFAULT_OUT: &str = "run.mcap";

/// The live view's rate of per-step channels without `--live-rate`, Hz.
pub const DEFAULT_LIVE_RATE_HZ: f64 = 100.0;

/// Sets `target` when `value` is given.
pub fn set<T: Copy>(target: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *target = v;
    }
}

/// Refuses `--cpu N` for a CPU this process may not run on (known before anything starts).
///
/// # Errors
/// A one-line message naming the CPU and those it may run on.
pub fn check_cpu_flag(cpu: Option<haptic_lab::scenario::CpuChoice>) -> Result<(), String> {
    match cpu {
        Some(haptic_lab::scenario::CpuChoice::Index(cpu)) => haptic_realtime::check_cpu(cpu)
            .map_err(|allowed| format!("--cpu {cpu}: this process may run on CPUs {allowed} only")),
        _ => Ok(()),
    }
}

/// Which of the flags a scheme may not use were given (to a run or a sweep).
#[derive(Clone, Copy, Debug, Default)]
pub struct GivenRates {
    /// `--b` (a sweep: as an axis).
    pub b: bool,
    /// `--damping`.
    pub damping: bool,
    /// `--drift-compensation` (a rendering sweep: a compensation other than `off`).
    pub drift_compensation: bool,
    /// `--n` (a sweep: as an axis).
    pub n: bool,
    /// `--downsample`.
    pub downsample: bool,
}

/// Refuses `--b` for a scheme without waves (the power-variable schemes and the single-rate
/// reference), `--damping` for one without the controller damper (the wave schemes and the
/// single-rate reference), `--drift-compensation` for one without the wave VE, and `--n`
/// and `--downsample` for the single-rate reference: given as flags, each would be ignored
/// (a run would run as without it, a sweep's rows would be the same). A config file may
/// hold them all: it may be run with any scheme.
///
/// # Errors
/// A one-line message naming the flag, the schemes it applies to and the run's.
pub fn refuse_ignored_rates(scheme: SchemeKind, given: GivenRates) -> Result<(), String> {
    use SchemeKind::{Conventional, Eba, Pspm, Tdpa};
    let damped = matches!(scheme, Conventional | Tdpa | Eba | Pspm);
    if given.b && !scheme.is_wave() {
        return Err(format!(
            "--b (the wave impedance) applies to --scheme wave and wave-filter-bank, and the scheme is {scheme}"
        ));
    }
    if given.damping && !damped {
        return Err(format!(
            "--damping (the controller's damper) applies to --scheme conventional, tdpa, eba and pspm, and the scheme is {scheme}"
        ));
    }
    if given.drift_compensation && !scheme.is_wave() {
        return Err(format!(
            "--drift-compensation is the wave VE's: it applies to --scheme wave and wave-filter-bank, and the scheme is {scheme}"
        ));
    }
    let rate_flags = [("n", given.n), ("downsample", given.downsample)];
    match rate_flags.iter().find(|(_, given)| *given) {
        Some((flag, _)) if scheme == SchemeKind::SingleRate => Err(format!(
            "--{flag} is a rate transition's, and --scheme single-rate has none (its VE runs every control period)"
        )),
        _ => Ok(()),
    }
}

/// The rate flags given to a command of `rates` and the shared `common` flags.
#[must_use]
pub fn given_rates(rates: &RateArgs, common: &ScenarioArgs) -> GivenRates {
    GivenRates {
        b: rates.b.is_some(),
        damping: common.damping.is_some(),
        drift_compensation: common.drift_compensation.is_some(),
        n: rates.n.is_some(),
        downsample: common.downsample.is_some(),
    }
}

/// [`refuse_ignored_rates`] for a command that compares `schemes`: a flag is refused when
/// none of them uses it.
///
/// # Errors
/// The first scheme's message for a flag every scheme of the list would ignore.
pub fn refuse_ignored_by_all(schemes: &[SchemeKind], given: GivenRates) -> Result<(), String> {
    let none = GivenRates::default();
    let each = [
        GivenRates { b: given.b, ..none },
        GivenRates { damping: given.damping, ..none },
        GivenRates { drift_compensation: given.drift_compensation, ..none },
        GivenRates { n: given.n, ..none },
        GivenRates { downsample: given.downsample, ..none },
    ];
    for flag in each {
        let refusals: Vec<String> =
            schemes.iter().filter_map(|&s| refuse_ignored_rates(s, flag).err()).collect();
        if refusals.len() == schemes.len() {
            if let Some(first) = refusals.into_iter().next() {
                return Err(first);
            }
        }
    }
    Ok(())
}

impl ScenarioArgs {
    /// The scenario: the config file (or the defaults), then every shared flag given.
    ///
    /// # Errors
    /// [`ConfigFileError`] if the config file is unreadable or invalid.
    pub fn scenario(&self) -> Result<Scenario, ConfigFileError> {
        let mut s = match &self.config {
            Some(path) => load_scenario(path)?,
            None => Scenario::default(),
        };
        set(&mut s.downsample, self.downsample);
        set(&mut s.scenario, self.scenario);
        set(&mut s.damping_nms_per_rad, self.damping);
        set(&mut s.device_damping_nms_per_rad, self.device_damping);
        if self.coupling.is_some() {
            s.coupling_nm_per_rad = self.coupling;
        }
        if self.max_pc_damping.is_some() {
            s.max_pc_damping_nms_per_rad = self.max_pc_damping;
        }
        if self.local_stiffness.is_some() {
            s.local_stiffness_nm_per_rad = self.local_stiffness;
        }
        if self.local_damping.is_some() {
            s.local_damping_nms_per_rad = self.local_damping;
        }
        set(&mut s.duration_s, self.duration);
        set(&mut s.seed, self.seed);
        set(&mut s.link.delay_ms, self.delay_ms);
        set(&mut s.link.loss, self.loss);
        s.faults.extend(self.inject_fault.iter().copied());
        if self.watchdog.is_some() {
            s.watchdog_rad_s = self.watchdog;
        }
        set(&mut s.velocity, self.velocity);
        set(&mut s.drift_compensation, self.drift_compensation);
        self.ve.apply(&mut s.ve).map_err(ConfigFileError::Flag)?;
        Ok(s)
    }
}

impl ScenarioArgs {
    /// Refuses a parameter of a scheme other than the run's (`s.scheme`, from the flags or the
    /// file), given as a flag or set in the file (the optional ones: the device damping's
    /// default is the device's, so only its flag is judged).
    ///
    /// # Errors
    /// A one-line message naming the flag (and the file's key) and the schemes it applies to.
    pub fn check_scheme_applies(&self, s: &Scenario, schemes: &[SchemeKind]) -> Result<(), String> {
        use SchemeKind::{Eba, Pspm, Tdpa, WaveFilterBank};
        let given: [(&str, &str, bool, &[SchemeKind], &str); 5] = [
            ("device-damping", "", self.device_damping.is_some(), &[Eba, Pspm], "eba and pspm"),
            ("coupling", "coupling_nm_per_rad", s.coupling_nm_per_rad.is_some(), &[Pspm], "pspm"),
            (
                "max-pc-damping",
                "max_pc_damping_nms_per_rad",
                s.max_pc_damping_nms_per_rad.is_some(),
                &[Tdpa],
                "tdpa",
            ),
            (
                "local-stiffness",
                "local_stiffness_nm_per_rad",
                s.local_stiffness_nm_per_rad.is_some(),
                &[WaveFilterBank],
                "wave-filter-bank",
            ),
            (
                "local-damping",
                "local_damping_nms_per_rad",
                s.local_damping_nms_per_rad.is_some(),
                &[WaveFilterBank],
                "wave-filter-bank",
            ),
        ];
        let ignored = |owners: &[SchemeKind]| !schemes.iter().any(|scheme| owners.contains(scheme));
        match given.iter().find(|(_, _, given, owners, _)| *given && ignored(owners)) {
            Some((flag, key, _, _, owners)) => {
                let key = if key.is_empty() { String::new() } else { format!(" (`{key}` in a file)") };
                let names: Vec<&str> = schemes.iter().map(|scheme| scheme.name()).collect();
                let run = match names.as_slice() {
                    [one] => format!("the scheme is {one}"),
                    many => format!("the schemes are {}", many.join(", ")),
                };
                Err(format!("--{flag}{key} applies to --scheme {owners}, and {run}"))
            }
            None => Ok(()),
        }
    }
}

/// What gives a 1-DOF run in this process something random, for [`refuse_unused_seed`].
pub const SEEDED_BY: &str = "--loss, or `encoder_noise_counts` in a --config file's [device] table";

/// Refuses `--seed` for a run with no encoder noise (`noise_counts`) and no loss on its link
/// (`loss`): nothing else is random, so the seed would change nothing. `seeded_by` says what
/// would give the command's runs something random.
///
/// # Errors
/// A one-line message naming what the seed seeds.
pub fn refuse_unused_seed(
    seed: Option<u64>,
    noise_counts: f64,
    loss: f64,
    seeded_by: &str,
) -> Result<(), String> {
    match seed {
        Some(seed) if noise_counts <= 0.0 && loss <= 0.0 => Err(format!(
            "--seed {seed} seeds the encoder's noise and the link's losses, and this run has neither ({seeded_by})"
        )),
        _ => Ok(()),
    }
}

impl RunArgs {
    /// The scenario: the config file (or the defaults), then every flag given.
    ///
    /// # Errors
    /// [`ConfigFileError`] if the config file is unreadable or invalid.
    pub fn scenario(&self) -> Result<Scenario, ConfigFileError> {
        let mut s = self.common.scenario()?;
        s.realtime |= self.ve_at.is_some() || matches!(self.backend, Some(BackendChoice::Remote(_)));
        self.model.wall.check_applies(&s.ve).map_err(ConfigFileError::Flag)?;
        self.model.apply(&mut s);
        self.common.check_scheme_applies(&s, &[s.scheme]).map_err(ConfigFileError::Flag)?;
        // a device on a wire simulates its own encoder: its `haptic device` takes the seed
        let (noise, seeded_by) = match self.backend {
            Some(BackendChoice::Remote(_)) => {
                (0.0, "the device's encoder is its own: give `haptic device` the seed")
            }
            _ => (s.device.encoder_noise_counts, SEEDED_BY),
        };
        refuse_unused_seed(self.common.seed, noise, s.link.loss, seeded_by).map_err(ConfigFileError::Flag)?;
        self.rates.apply(&mut s);
        self.check_rates_apply(s.scheme).map_err(ConfigFileError::Flag)?;
        s.realtime |= self.realtime;
        self.check_realtime_applies(s.realtime).map_err(ConfigFileError::Flag)?;
        self.check_loop_is_here().map_err(ConfigFileError::Flag)?;
        set(&mut s.ve_cost_ms, self.ve_cost_ms);
        set(&mut s.rt_priority, self.rt_priority);
        set(&mut s.cpu, self.cpu);
        Ok(s)
    }

    /// Where the run is recorded (`--out`, `run.mcap` without it).
    #[must_use]
    pub fn out(&self) -> &std::path::Path {
        self.out.as_deref().unwrap_or(std::path::Path::new(DEFAULT_OUT))
    }

    /// How the recording is encoded (`--encoding`, JSON without it).
    #[must_use]
    pub fn encoding(&self) -> haptic_logger::writer::Encoding {
        self.encoding.unwrap_or_default()
    }

    /// The live view's rate of per-step channels (`--live-rate`), Hz.
    #[must_use]
    pub fn live_rate_hz(&self) -> f64 {
        self.live_rate.unwrap_or(DEFAULT_LIVE_RATE_HZ)
    }

    /// Refuses the rate flags a run of `scheme` would ignore ([`refuse_ignored_rates`]).
    ///
    /// # Errors
    /// A one-line message naming the flag, the schemes it applies to and the run's.
    pub fn check_rates_apply(&self, scheme: SchemeKind) -> Result<(), String> {
        refuse_ignored_rates(scheme, given_rates(&self.rates, &self.common))
    }

    /// Refuses the real-time loop's options (`--cpu`, `--rt-priority`) on a run in virtual
    /// time, where they would be ignored (a config file may hold them: its `realtime` or a
    /// flag decides).
    ///
    /// # Errors
    /// A one-line message naming the flag and what makes a run real-time.
    pub fn check_realtime_applies(&self, realtime: bool) -> Result<(), String> {
        let given = [("cpu", self.cpu.is_some()), ("rt-priority", self.rt_priority.is_some())];
        match given.iter().find(|(_, given)| *given) {
            Some((flag, _)) if !realtime => Err(format!(
                "--{flag} applies to a run in real time (--realtime or --ve-at), and this one is in virtual time"
            )),
            _ => check_cpu_flag(self.cpu),
        }
    }

    /// Refuses the real-time loop's options with a device on a wire: its haptic loop, and
    /// the VE's emulated cost, run as the device runs them (`haptic device --rt-priority`,
    /// `--cpu`).
    ///
    /// # Errors
    /// A one-line message naming the flag and where it belongs.
    pub fn check_loop_is_here(&self) -> Result<(), String> {
        if !matches!(self.backend, Some(BackendChoice::Remote(_))) {
            return Ok(());
        }
        let given = [
            ("cpu", self.cpu.is_some()),
            ("rt-priority", self.rt_priority.is_some()),
            ("ve-cost-ms", self.ve_cost_ms.is_some()),
        ];
        match given.iter().find(|(_, given)| *given) {
            Some((flag, _)) => Err(format!(
                "--{flag} is for a haptic loop here, and with a device on a wire the loop runs on the device (give `haptic device` its --cpu and --rt-priority)"
            )),
            None => Ok(()),
        }
    }

    /// Refuses the options of a part the run does not have: the link's (`--link-timeout-ms`
    /// without a wire, `--telemetry-every` without a device on one), the recording's
    /// (`--encoding` and `--out` with `--no-record`) and the live view's (`--live-rate` without `--live`).
    ///
    /// # Errors
    /// A one-line message naming the flag and what it needs.
    pub fn check_parts_apply(&self, multi_axis: bool) -> Result<(), String> {
        let device_on_wire = matches!(self.backend, Some(BackendChoice::Remote(_)));
        let wire = device_on_wire || self.ve_at.is_some();
        // (a multi-axis run refuses its wire's flags itself: it takes --ve-at, no --backend)
        let refusals = [
            (
                !multi_axis && self.link_timeout_ms.is_some() && !wire,
                "--link-timeout-ms applies to a wire: give it with --ve-at or --backend udp:|serial:",
            ),
            (
                !multi_axis && self.telemetry_every.is_some() && !device_on_wire,
                "--telemetry-every applies to a device on a wire: give it with --backend udp:|serial:",
            ),
            (
                self.encoding.is_some() && self.no_record,
                "--encoding is the recording's, and --no-record makes none",
            ),
            (self.out.is_some() && self.no_record, "--out names the recording, and --no-record makes none"),
            (
                self.live_rate.is_some() && self.live.is_none(),
                "--live-rate is the live view's: give it with --live",
            ),
        ];
        match refusals.iter().find(|(refused, _)| *refused) {
            Some((_, why)) => Err((*why).to_owned()),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use std::fmt::Display;

    /// The possible values of `--long` of the subcommand at `path`.
    fn possible_values(path: &[&str], long: &str) -> Vec<String> {
        let mut command = Cli::command();
        for name in path {
            command = command.find_subcommand(name).unwrap_or_else(|| panic!("{path:?}")).clone();
        }
        let arg =
            command.get_arguments().find(|a| a.get_long() == Some(long)).unwrap_or_else(|| panic!("{long}"));
        arg.get_possible_values().iter().map(|v| v.get_name().to_owned()).collect()
    }

    fn names<T: Display>(all: &[T]) -> Vec<String> {
        all.iter().map(ToString::to_string).collect()
    }

    #[test]
    fn the_command_line_lists_every_choice_as_its_core_enum_names_it() {
        let schemes = names(&SchemeKind::ALL);
        assert_eq!(
            schemes,
            [
                "wave",
                "conventional",
                "single-rate",
                "tdpa",
                "eba",
                "pspm",
                "wave-filter-bank",
                "model-mediated"
            ]
        );
        for path in [
            &["run"][..],
            &["sweep", "stability"],
            &["sweep", "rendering"],
            &["sweep", "zwidth"],
            &["analyze", "impedance"],
        ] {
            assert_eq!(possible_values(path, "scheme"), schemes, "{path:?}");
        }
        for path in [
            &["run"][..],
            &["sweep", "stability"],
            &["sweep", "zwidth"],
            &["device"],
            &["analyze", "scattering"],
            &["analyze", "energy"],
        ] {
            assert_eq!(possible_values(path, "downsample"), names(&DownsampleRule::ALL), "{path:?}");
        }
        for path in [&["run"][..], &["sweep", "rendering"], &["sweep", "zwidth"], &["analyze", "impedance"]] {
            assert_eq!(possible_values(path, "ve-integration"), names(&Integration::ALL), "{path:?}");
        }
        assert_eq!(possible_values(&["analyze", "scattering"], "variables"), names(&Block::ALL));
    }

    #[test]
    fn the_toml_spells_every_choice_as_the_command_line() {
        for kind in SchemeKind::ALL {
            assert_eq!(serde_json::to_value(kind).unwrap(), kind.name());
            assert_eq!(serde_json::from_value::<SchemeKind>(kind.name().into()).unwrap(), kind);
        }
        for rule in DownsampleRule::ALL {
            assert_eq!(serde_json::to_value(rule).unwrap(), rule.name());
            assert_eq!(serde_json::from_value::<DownsampleRule>(rule.name().into()).unwrap(), rule);
        }
        for integration in Integration::ALL {
            assert_eq!(serde_json::to_value(integration).unwrap(), integration.name());
            assert_eq!(
                serde_json::from_value::<Integration>(integration.name().into()).unwrap(),
                integration
            );
        }
    }

    #[test]
    fn each_choice_parses_into_the_core_value_it_names() {
        let cli = Cli::try_parse_from([
            "haptic",
            "run",
            "--scheme",
            "conventional",
            "--downsample",
            "first",
            "--ve-integration",
            "explicit",
        ])
        .unwrap();
        let Command::Run(run) = cli.command else { panic!("{cli:?}") };
        assert_eq!(run.model.scheme, Some(SchemeKind::Conventional));
        assert_eq!(run.common.downsample, Some(DownsampleRule::First));
        assert_eq!(run.model.wall.ve_integration, Some(Integration::Explicit));
        let s = run.scenario().unwrap();
        assert_eq!(
            (s.scheme, s.downsample, s.ve_integration),
            (SchemeKind::Conventional, DownsampleRule::First, Some(Integration::Explicit))
        );

        let cli = Cli::try_parse_from(["haptic", "sweep", "zwidth", "--out", "z.csv"]).unwrap();
        let Command::Sweep(SweepCommand::Zwidth(zwidth)) = cli.command else { panic!("{cli:?}") };
        assert_eq!(
            (zwidth.scheme, zwidth.ve_integration),
            (vec![SchemeKind::Wave], Integration::ALL.to_vec())
        );
        let cli =
            Cli::try_parse_from(["haptic", "analyze", "impedance", "--scheme", "conventional,wave"]).unwrap();
        let Command::Analyze(AnalyzeCommand::Impedance(impedance)) = cli.command else { panic!("{cli:?}") };
        assert_eq!(impedance.scheme, [SchemeKind::Conventional, SchemeKind::Wave]);
        let cli = Cli::try_parse_from(["haptic", "analyze", "impedance"]).unwrap();
        let Command::Analyze(AnalyzeCommand::Impedance(impedance)) = cli.command else { panic!("{cli:?}") };
        assert_eq!(impedance.scheme, [SchemeKind::Wave, SchemeKind::Conventional, SchemeKind::SingleRate]);
        let cli = Cli::try_parse_from(["haptic", "analyze", "scattering", "--variables", "power"]).unwrap();
        let Command::Analyze(AnalyzeCommand::Scattering(scattering)) = cli.command else { panic!("{cli:?}") };
        assert_eq!(scattering.variables, Block::Power);
        // `--scheme` names a scheme, and the analysis chooses variables
        assert!(Cli::try_parse_from(["haptic", "analyze", "scattering", "--scheme", "wave"]).is_err());
    }

    #[test]
    fn a_wrong_name_is_refused_with_every_name_it_could_have_been() {
        let error = |args: &[&str]| Cli::try_parse_from(args).unwrap_err().render().to_string();
        let wrong = error(&["haptic", "run", "--scheme", "wavee"]);
        assert!(wrong.starts_with("error: invalid value 'wavee' for '--scheme <SCHEME>'\n"), "{wrong}");
        assert!(
            wrong.contains(
                "[possible values: wave, conventional, single-rate, tdpa, eba, pspm, wave-filter-bank, model-mediated]"
            ),
            "{wrong}"
        );
        assert!(wrong.contains("tip: a similar value exists: 'wave'"), "{wrong}");
        let wrong = error(&["haptic", "run", "--downsample", "x"]);
        assert!(wrong.contains("[possible values: first, mean, lowpass]"), "{wrong}");
        let wrong = error(&["haptic", "sweep", "zwidth", "--out", "z.csv", "--ve-integration", "implicit,x"]);
        assert!(wrong.contains("invalid value 'x' for '--ve-integration <VE_INTEGRATION>'"), "{wrong}");
        assert!(wrong.contains("[possible values: implicit, explicit]"), "{wrong}");
        let wrong = error(&["haptic", "analyze", "scattering", "--variables", "Wave"]);
        assert!(wrong.contains("[possible values: power, wave]"), "{wrong}");
    }
}
