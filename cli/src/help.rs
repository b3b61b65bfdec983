//! The command line as `--help` shows it: every option that overrides a scenario shows the
//! scenario's default (`[default: …]`), taken from the defaults themselves, so the help
//! cannot disagree with what a run without the flag does.
//!
//! The scenario's options are `Option`s (a flag overrides the config file, which overrides
//! the defaults), so clap knows no default of its own for them; this module adds the one a
//! run without the flag and without a config file uses.

use crate::args::Cli;
use clap::CommandFactory;
use haptic_lab::environment::VeParams;
use haptic_lab::scenario::Scenario;
use serde_json::Value;

/// The options of a scenario and where their default lives in its JSON form: the scenario's
/// own fields, then each environment's parameters.
const SCENARIO_DEFAULTS: [(&str, &str); 19] = [
    ("scheme", "/scheme"),
    ("scenario", "/scenario"),
    ("period", "/period_s"),
    ("n", "/n"),
    ("b", "/b"),
    ("damping", "/damping_nms_per_rad"),
    ("device-damping", "/device_damping_nms_per_rad"),
    ("downsample", "/downsample"),
    ("velocity", "/velocity"),
    ("drift-compensation", "/drift_compensation"),
    ("duration", "/duration_s"),
    ("seed", "/seed"),
    ("delay-ms", "/link/delay_ms"),
    ("loss", "/link/loss"),
    ("ve-cost-ms", "/ve_cost_ms"),
    ("rt-priority", "/rt_priority"),
    ("cpu", "/cpu"),
    ("stiffness", "/wall/stiffness_nm_per_rad"),
    ("wall-damping", "/wall/damping_nms_per_rad"),
];

/// Each environment's options: (option, environment, field of its parameters).
const ENVIRONMENT_DEFAULTS: [(&str, &str, &str); 10] = [
    ("detents", "detents", "/count"),
    ("detent-torque", "detents", "/torque_nm"),
    ("block-mass", "block", "/mass_kg_m2"),
    ("block-spring", "block", "/spring_nm_per_rad"),
    ("block-coulomb", "block", "/coulomb_nm"),
    ("viscous", "friction", "/viscous_nms_per_rad"),
    ("coulomb", "friction", "/coulomb_nm"),
    ("set-point", "spring", "/set_point_rad"),
    ("spring-stiffness", "spring", "/stiffness_nm_per_rad"),
    ("boxes", "rapier-boxes", "/boxes"),
];

/// The defaults of options that are not a scenario's (optional so that a flag given where
/// it cannot take effect is refused), as a run without them uses them.
const COMMAND_DEFAULTS: [(&str, &str); 6] = [
    ("encoding", "json"),
    ("compensations", "off,tank:0.05:0.02,tank:0.1:0.02,tank:0.15:0.02,tank:0.3:0.02,tank:1:0.02; off for a scheme without the wave VE"),
    ("backend", "sim"),
    ("device", "none, the 1-DOF handle"),
    ("space", "task"),
    ("watchdog", "none"),
];

/// The host's flags, which `haptic device` refuses (the host's hello sets them for each
/// run): hidden from its help, with the environment's ([`ENVIRONMENT_FLAGS`]).
pub const HOSTS_FLAGS: [&str; 17] = [
    "b",
    "n",
    "damping",
    "device-damping",
    "coupling",
    "max-pc-damping",
    "local-stiffness",
    "local-damping",
    "downsample",
    "duration",
    "delay-ms",
    "loss",
    "watchdog",
    "velocity",
    "drift-compensation",
    "ve",
    "boxes",
];

/// The parameters of the 1-DOF environments other than the wall (but `--boxes`, which the
/// multi-axis table takes too), which the commands that measure the wall (`analyze
/// impedance`, `sweep zwidth`) refuse as `haptic device` does.
pub const ENVIRONMENT_FLAGS: [&str; 9] = [
    "detents",
    "detent-torque",
    "block-mass",
    "block-spring",
    "block-coulomb",
    "viscous",
    "coulomb",
    "set-point",
    "spring-stiffness",
];

/// Flags a command shares with the others but refuses, each with its reason (a fault or a
/// watchdog would stop a sweep's runs early; an impedance measurement sets each run's
/// length and, as the Z-width, measures the wall): hidden from its help, still parsed so
/// the refusal can say why. (`sweep zwidth` keeps `--ve`: a multi-axis device's search takes
/// its wall, sphere or fixture, and refuses the table.)
const REFUSED: [(&[&str], &[&str]); 9] = [
    (&["device"], &HOSTS_FLAGS),
    (&["device"], &ENVIRONMENT_FLAGS),
    (&["analyze", "impedance"], &["duration", "scenario", "inject-fault", "watchdog", "ve", "boxes"]),
    (&["analyze", "impedance"], &ENVIRONMENT_FLAGS),
    (&["sweep", "stability"], &["inject-fault", "watchdog"]),
    (&["sweep", "zwidth"], &["inject-fault", "watchdog", "boxes"]),
    (&["sweep", "zwidth"], &ENVIRONMENT_FLAGS),
    (&["sweep", "rendering"], &["inject-fault", "watchdog", "velocity", "drift-compensation"]),
    (
        &["sweep", "shootout"],
        &["inject-fault", "watchdog", "delay-ms", "loss", "scheme", "stiffness", "scenario"],
    ),
];

/// Hides each flag of [`REFUSED`] from its command's help.
fn without_refused(mut command: clap::Command) -> clap::Command {
    for (path, longs) in REFUSED {
        command = hide(command, path, longs);
    }
    command
}

fn hide(command: clap::Command, path: &[&str], longs: &[&str]) -> clap::Command {
    match path.split_first() {
        Some((name, rest)) => command.mut_subcommand(*name, |sub| hide(sub, rest, longs)),
        None => {
            let ids: Vec<clap::Id> = command
                .get_arguments()
                .filter(|a| a.get_long().is_some_and(|long| longs.contains(&long)))
                .map(|a| a.get_id().clone())
                .collect();
            ids.into_iter().fold(command, |command, id| command.mut_arg(id, |arg| arg.hide(true)))
        }
    }
}

/// Examples for each subcommand's long help (`haptic run --help`), each one line a user can
/// type (a test parses every one).
const EXAMPLES: [(&[&str], &[&str]); 15] = [
    (&["run"], &[
        "haptic run                                              # the paper's experiment, recorded to run.mcap",
        "haptic run --config examples/best-wall.toml --duration 60 --json",
        "haptic run --ve detents --detents 24 --scenario free-space",
        "haptic run --realtime --duration 600 --live",
        "haptic run --duration 600 --encoding protobuf --out long.mcap   # the faster encoding",
    ]),
    (&["inspect"], &["haptic inspect run.mcap", "haptic inspect run.mcap --json"]),
    (&["export"], &["haptic export run.mcap --csv out/"]),
    (&["plot"], &["haptic plot run.mcap -o fig6.png"]),
    (&["analyze", "scattering"], &[
        "haptic analyze scattering --variables wave --n 50 --plot fig2.png",
        "haptic analyze scattering --variables power --model implemented --downsample first --n 50",
    ]),
    (&["analyze", "energy"], &["haptic analyze energy --trials 100 --json"]),
    (&["analyze", "impedance"], &["haptic analyze impedance --scheme wave,single-rate --plot bode.png"]),
    (&["sweep", "stability"], &["haptic sweep stability --b 0.5:3:20 --n 5:100:20 --out map.csv --plot map.png"]),
    (&["sweep", "zwidth"], &["haptic sweep zwidth --scheme wave,conventional --damping 2 --out zwidth.csv --plot zwidth.png"]),
    (&["sweep", "rendering"], &["haptic sweep rendering --stiffness 1000 --duration 60 --out r.csv --plot r.png"]),
    (&["sweep", "shootout"], &[
        "haptic sweep shootout --duration 60 --out shootout.csv --markdown shootout.md --plot shootout.png",
        "haptic sweep shootout --schemes wave,pspm --stiffnesses 100,1000 --drift-compensation tank --out s.csv",
    ]),
    (&["serve-ve"], &[
        "haptic serve-ve --udp 127.0.0.1:47100 &",
        "haptic run --ve-at udp:127.0.0.1:47100 --config examples/best-wall.toml",
        "haptic run --ve-at udp:127.0.0.1:47100 --device pantograph --ve boxes",
    ]),
    (&["device"], &[
        "haptic device --serial pty &                    # prints serial:/dev/pts/N",
        "haptic device --udp 127.0.0.1:47200 --once",
    ]),
    (&["completions"], &["haptic completions bash > ~/.local/share/bash-completion/completions/haptic"]),
    (&["man"], &["haptic man > haptic.1 && man ./haptic.1"]),
];

/// Puts each subcommand's [`EXAMPLES`] after its long help, and a few of them after its
/// parent's.
fn with_examples(mut command: clap::Command) -> clap::Command {
    fn add(command: clap::Command, path: &[&str], text: &str) -> clap::Command {
        match path.split_first() {
            Some((name, rest)) => command.mut_subcommand(*name, |sub| add(sub, rest, text)),
            None => command.after_long_help(text.to_owned()),
        }
    }
    for (path, lines) in EXAMPLES {
        let text = format!("Examples:\n  {}", lines.join("\n  "));
        command = add(command, path, &text);
    }
    // a command of subcommands shows the first example of each (of its first subcommand's,
    // for one with subcommands of its own)
    for parent in [&[][..], &["analyze"], &["sweep"]] {
        let mut firsts: Vec<&str> = Vec::new();
        let mut children: Vec<&str> = Vec::new();
        for (path, lines) in EXAMPLES {
            if let Some(child) = path.strip_prefix(parent).and_then(|rest| rest.first()) {
                if !children.contains(child) {
                    children.push(child);
                    firsts.extend(lines.first());
                }
            }
        }
        let text = format!("Examples (each subcommand's help has more):\n  {}", firsts.join("\n  "));
        command = add(command, parent, &text);
    }
    command
}

/// A JSON value as a flag takes it: strings without quotes.
fn shown(value: &Value) -> Option<String> {
    match value {
        Value::String(text) => Some(text.clone()),
        // 100, not 100.0: as one would type it
        Value::Number(number) => Some(number.as_f64().map_or_else(|| number.to_string(), |x| x.to_string())),
        Value::Bool(flag) => Some(flag.to_string()),
        _ => None,
    }
}

/// Every scenario option's default, as `(long name, value)`.
#[must_use]
pub fn scenario_defaults() -> Vec<(&'static str, String)> {
    let scenario = serde_json::to_value(Scenario::default()).unwrap_or(Value::Null);
    let mut defaults: Vec<(&'static str, String)> = SCENARIO_DEFAULTS
        .iter()
        .filter_map(|&(long, pointer)| scenario.pointer(pointer).and_then(shown).map(|v| (long, v)))
        .collect();
    defaults.push(("ve", VeParams::default().name().to_owned()));
    for (long, environment, pointer) in ENVIRONMENT_DEFAULTS {
        if let Some(value) = environment_default(environment, pointer) {
            defaults.push((long, value));
        }
    }
    defaults
}

/// The default of an environment's parameter at `pointer` (JSON) of its `[ve]` table.
fn environment_default(environment: &str, pointer: &str) -> Option<String> {
    let params = VeParams::named(environment).ok().and_then(|p| serde_json::to_value(p).ok())?;
    params.pointer(pointer).and_then(shown)
}

/// Appends `[default: …]` to the help of every option of `command` and its subcommands that
/// names a scenario parameter and has no default of clap's own.
fn with_defaults(command: clap::Command, defaults: &[(&'static str, String)]) -> clap::Command {
    let mut command = command;
    for (long, value) in defaults {
        let id = command.get_arguments().find(|a| a.get_long() == Some(long)).map(|a| a.get_id().clone());
        if let Some(id) = id {
            command = command.mut_arg(id, |arg| {
                if !arg.get_default_values().is_empty() {
                    return arg;
                }
                let help = arg.get_help().map(ToString::to_string).unwrap_or_default();
                if help.contains(&format!("Default {value}")) || help.contains("[default: ") {
                    return arg; // said in its own words, or the command's own default
                }
                arg.help(format!("{help} [default: {value}]"))
            });
        }
    }
    // `--live` alone serves on the default address (clap does not show a missing value's)
    if command.get_arguments().any(|a| a.get_long() == Some("live")) {
        command = command.mut_arg("live", |arg| {
            let help = arg.get_help().map(ToString::to_string).unwrap_or_default();
            arg.help(format!("{help} [default: off; without ADDR: {}]", haptic_live::DEFAULT_ADDRESS))
        });
    }
    let names: Vec<String> = command.get_subcommands().map(|s| s.get_name().to_owned()).collect();
    for name in names {
        command = command.mut_subcommand(name, |sub| with_defaults(sub, defaults));
    }
    command
}

/// Where a command's default differs from the scenario's: `sweep shootout` runs the
/// power-path schemes over the paper's damper.
fn with_own_defaults(command: clap::Command) -> clap::Command {
    let damping = crate::commands::shootout::DAMPING_NMS_PER_RAD;
    let said = |arg: clap::Arg, default: &str| {
        let help = arg.get_help().map(ToString::to_string).unwrap_or_default();
        arg.help(format!("{help} [default: {default}]"))
    };
    // (a sweep's --out has no default: it is required); a multi-axis run's impedance and
    // wall are in other units, with defaults of their own
    let (one, space) = (Scenario::default(), haptic_lab::space::scenario::SpaceScenario::default());
    let b = format!("{}; with --device: {} N·s/m", one.b, space.b_ns_per_m);
    let stiffness =
        format!("{}; with --device: {} N/m", one.wall.stiffness_nm_per_rad, space.stiffness_n_per_m);
    let wall_damping =
        format!("{}; with --device: {} N·s/m", one.wall.damping_nms_per_rad, space.damping_ns_per_m);
    let boxes = format!(
        "{}; with --device: {}",
        environment_default("rapier-boxes", "/boxes").unwrap_or_default(),
        space.boxes
    );
    // (on the commands that take --device, where each of these options is one of theirs
    // without a default of clap's own)
    let device_defaults = |command: clap::Command| {
        [("b", &b), ("stiffness", &stiffness), ("wall_damping", &wall_damping), ("boxes", &boxes)]
            .into_iter()
            .fold(command, |command, (id, default)| {
                if command.get_arguments().any(|a| a.get_id() == id && a.get_default_values().is_empty()) {
                    command.mut_arg(id, |arg| said(arg, default))
                } else {
                    command
                }
            })
    };
    let command = command.mut_subcommand("run", |run| {
        device_defaults(run.mut_arg("out", |arg| said(arg, crate::args::DEFAULT_OUT)))
    });
    command.mut_subcommand("sweep", |sweep| {
        let sweep = ["stability", "zwidth", "rendering"]
            .into_iter()
            .fold(sweep, |sweep, name| sweep.mut_subcommand(name, device_defaults));
        sweep.mut_subcommand("shootout", |shootout| {
            shootout.mut_arg("damping", |arg| {
                let help = arg.get_help().map(ToString::to_string).unwrap_or_default();
                arg.help(format!("{help} [default: {damping}, the paper's comparison]"))
            })
        })
    })
}

/// The `haptic` command, its help showing every default.
#[must_use]
pub fn command() -> clap::Command {
    let command = with_own_defaults(Cli::command());
    let mut defaults = scenario_defaults();
    defaults.extend(COMMAND_DEFAULTS.iter().map(|&(long, value)| (long, value.to_owned())));
    defaults.push(("live-rate", crate::args::DEFAULT_LIVE_RATE_HZ.to_string()));
    with_examples(without_refused(with_defaults(command, &defaults)))
}

/// Writes `bytes` to stdout; a reader that has gone ends the command quietly (exit 141, as
/// for every other command).
fn print_bytes(bytes: &[u8]) -> Result<(), String> {
    use std::io::Write;
    match std::io::stdout().write_all(bytes).and_then(|()| std::io::stdout().flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(141),
        result => result.map_err(|e| format!("cannot write to stdout: {e}")),
    }
}

/// Writes `shell`'s completions for `haptic` to stdout.
///
/// # Errors
/// A one-line message if stdout cannot be written.
pub fn completions(shell: clap_complete::Shell) -> Result<(), String> {
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut command(), "haptic", &mut script);
    print_bytes(&script)
}

/// Writes the manual page of `haptic` (roff) to stdout, its subcommands' pages after it.
///
/// # Errors
/// A one-line message if stdout cannot be written.
pub fn man() -> Result<(), String> {
    let mut page = Vec::new();
    man_pages(command(), &mut page)?;
    print_bytes(&page)
}

/// Renders `command`'s page into `page`, then each of its subcommands' (theirs too), each
/// named by its path (`haptic-analyze-scattering`) so that the pages' references to one
/// another name pages that exist.
fn man_pages(command: clap::Command, page: &mut Vec<u8>) -> Result<(), String> {
    let command = command.disable_help_subcommand(true);
    let name = command.get_name().to_owned();
    clap_mangen::Man::new(command.clone()).title(name.clone()).render(page).map_err(|e| e.to_string())?;
    for sub in command.get_subcommands() {
        let path = format!("{name}-{}", sub.get_name());
        // the synopsis as one types it: `haptic analyze scattering`
        let typed = format!("{} {}", command.get_bin_name().unwrap_or(&name), sub.get_name());
        man_pages(sub.clone().name(path).bin_name(typed), page)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn help_of(path: &[&str]) -> String {
        let mut command = command();
        for name in path {
            command = command.find_subcommand(name).unwrap_or_else(|| panic!("{path:?}")).clone();
        }
        command.render_long_help().to_string()
    }

    #[test]
    fn every_scenario_option_has_a_default() {
        let defaults = scenario_defaults();
        assert_eq!(defaults.len(), SCENARIO_DEFAULTS.len() + 1 + ENVIRONMENT_DEFAULTS.len(), "{defaults:?}");
    }

    #[test]
    fn run_help_shows_the_defaults_a_run_uses() {
        let help = help_of(&["run"]);
        for shown in [
            "Wave impedance b, N·m·s/rad (> 0) [default: 1.5; with --device: 10 N·s/m]",
            "Rate ratio n = T_ve / T (integer >= 1) [default: 50]",
            "Control period T, s [default: 0.001]",
            "Wall stiffness K, N·m/rad [default: 100; with --device: 1000 N/m]",
            "Wall damping D, N·m·s/rad [default: 0.5; with --device: 0 N·s/m]",
            "[default: wave]",
            "[default: paper-wall]",
            "[default: mean]",
            "[default: backward]",
            "[default: off]",
            "Duration, s [default: 5]",
            "Default 80;",
            "[default: off; without ADDR: 127.0.0.1:8765]",
        ] {
            assert!(help.contains(shown), "run --help lacks {shown:?}:\n{help}");
        }
    }

    #[test]
    fn the_top_level_help_names_every_subcommand() {
        let top = command();
        let help = top.clone().render_help().to_string();
        for command in top.get_subcommands() {
            for sub in command.get_subcommands() {
                assert!(
                    help.contains(&format!("`{}`", sub.get_name())),
                    "{} {}:\n{help}",
                    command.get_name(),
                    sub.get_name()
                );
            }
        }
    }

    #[test]
    fn each_command_lists_only_the_options_it_uses() {
        let device = help_of(&["device"]);
        for used in [
            "--udp",
            "--serial",
            "--period",
            "--scenario",
            "--seed",
            "--config",
            "--inject-fault",
            "--key-file",
        ] {
            assert!(device.contains(used), "device --help lacks {used}:\n{device}");
        }
        for host in HOSTS_FLAGS.iter().chain(&ENVIRONMENT_FLAGS) {
            assert!(
                !device.contains(&format!("--{host} ")),
                "device --help lists the host's --{host}:\n{device}"
            );
        }
        let impedance = help_of(&["analyze", "impedance"]);
        assert!(!impedance.contains("--duration") && !impedance.contains("--inject-fault"), "{impedance}");
        let zwidth = help_of(&["sweep", "zwidth"]);
        for flag in ENVIRONMENT_FLAGS {
            let flag = format!("--{flag} ");
            assert!(!impedance.contains(&flag) && !zwidth.contains(&flag), "{flag}: {impedance}\n{zwidth}");
        }
        assert!(!impedance.contains("--ve ") && zwidth.contains("--ve "), "{impedance}\n{zwidth}");
        assert!(!impedance.contains("--boxes ") && !zwidth.contains("--boxes "), "{impedance}\n{zwidth}");
        let sweep = help_of(&["sweep", "stability"]);
        assert!(!sweep.contains("--watchdog") && sweep.contains("--duration"), "{sweep}");
        // the run takes them all
        let run = help_of(&["run"]);
        for flag in HOSTS_FLAGS.iter().chain(&ENVIRONMENT_FLAGS).chain(&["inject-fault", "watchdog"]) {
            assert!(run.contains(&format!("--{flag} ")), "run --help lacks --{flag}");
        }
    }

    #[test]
    fn every_subcommand_has_examples_and_every_example_parses() {
        fn leaves(command: &clap::Command, path: Vec<String>, out: &mut Vec<Vec<String>>) {
            if command.get_subcommands().next().is_none() {
                out.push(path.clone());
            }
            for sub in command.get_subcommands() {
                let mut deeper = path.clone();
                deeper.push(sub.get_name().to_owned());
                leaves(sub, deeper, out);
            }
        }
        let mut all = Vec::new();
        leaves(&Cli::command(), Vec::new(), &mut all);
        for path in all.iter().filter(|p| !p.is_empty()) {
            let names: Vec<&str> = path.iter().map(String::as_str).collect();
            assert!(
                EXAMPLES.iter().any(|(p, _)| *p == names.as_slice()),
                "no examples for haptic {}",
                names.join(" ")
            );
            assert!(help_of(&names).contains("Examples:\n  haptic "), "{names:?}");
        }
        // the commands of subcommands show one of each's
        for (parent, child) in [
            (&[][..], "haptic sweep stability"),
            (&["analyze"], "haptic analyze energy"),
            (&["sweep"], "haptic sweep shootout"),
        ] {
            let help = help_of(parent);
            assert!(
                help.contains("Examples (each subcommand's help has more):\n  haptic ")
                    && help.contains(child),
                "{parent:?}: {help}"
            );
        }
        for line in EXAMPLES.iter().flat_map(|(_, lines)| lines.iter()) {
            let typed = line.split('#').next().unwrap_or_default().split("&&").next().unwrap_or_default();
            let words: Vec<&str> =
                typed.split_whitespace().take_while(|w| !matches!(*w, "&" | ">")).collect();
            if let Err(e) = command().try_get_matches_from(&words) {
                panic!("{line}: {e}");
            }
        }
    }

    /// Options without a default: absent, the part they name is not there (no file, no
    /// wire, no fault, no cap); a new option is either shown with its default or added here.
    const WITHOUT_DEFAULT: [&str; 8] =
        ["config", "csv", "plot", "markdown", "key-file", "ve-at", "serial", "inject-fault"];

    #[test]
    fn every_option_that_has_a_default_shows_it() {
        fn walk(command: &clap::Command, path: &str, missing: &mut Vec<String>) {
            for arg in command.get_arguments() {
                let Some(long) = arg.get_long() else { continue };
                let takes_value = arg.get_action().takes_values();
                if !takes_value || arg.is_hide_set() || arg.is_required_set() || arg.is_positional() {
                    continue;
                }
                let help = arg
                    .get_long_help()
                    .or_else(|| arg.get_help())
                    .map(ToString::to_string)
                    .unwrap_or_default();
                // clap's `[default: …]`, or the default said in words (`Default 500`,
                // `(default: one per core)`)
                let shown = !arg.get_default_values().is_empty()
                    || ["[default: ", "Default ", "Default: ", "(default: ", "(default ", "default:"]
                        .iter()
                        .any(|said| help.contains(said));
                if !shown && !WITHOUT_DEFAULT.contains(&long) {
                    missing.push(format!("{path} --{long}"));
                }
            }
            for sub in command.get_subcommands() {
                walk(sub, &format!("{path} {}", sub.get_name()), missing);
            }
        }
        let mut missing = Vec::new();
        walk(&command(), "haptic", &mut missing);
        assert!(missing.is_empty(), "options whose help shows no default: {missing:#?}");
    }

    #[test]
    fn a_command_s_own_default_replaces_the_scenario_s() {
        let help = help_of(&["sweep", "shootout"]);
        assert!(help.contains("N·m·s/rad [default: 2, the paper's comparison]\n"), "{help}");
        let energy = help_of(&["analyze", "energy"]);
        assert!(
            energy.contains("[default: mean and first, each audited]") && !energy.contains("[default: mean]"),
            "{energy}"
        );
    }

    #[test]
    fn a_default_of_clap_s_own_is_not_shown_twice() {
        let help = help_of(&["analyze", "scattering"]);
        assert_eq!(help.matches("[default: 1.5]").count(), 1, "{help}");
    }
}
