//! A multi-axis scenario file: the TOML of a one-axis scenario's shape, its `[device]`
//! table naming a multi-axis device (`kind = "pantograph"` or `"cartesian"`); each value
//! unsaid is [`SpaceScenario::default`]'s.
//!
//! ```toml
//! b_ns_per_m = 10.0      # the wave impedance, N·s/m (per joint at the start pose: space = "joint")
//! n = 50
//! period_s = 0.001
//! duration_s = 60.0
//! space = "task"         # or "joint"
//! downsample = "mean"    # or "first"
//! ve_integration = "implicit"
//! velocity = "backward"  # each joint's estimator: backward | lowpass:HZ | foaw[:WINDOW[:NOISE_RAD]]
//! drift_compensation = "off"  # or "tank[:GAIN[:CAPACITY_J]]": the VE's port pulled to the device's
//! realtime = false       # wall-clock time (deadlines, the VE on its own thread) instead of virtual time
//! ve_cost_ms = 0.0       # emulated cost of each VE update in real time
//! rt_priority = 80       # SCHED_FIFO priority of the haptic thread in real time; 0: none
//! cpu = "auto"           # the CPU the haptic thread is pinned to in real time: an index, "auto" or "none"
//!
//! [device]
//! kind = "pantograph"    # or "cartesian"
//! counts_per_rev = 40000
//! # start_rad = [2.6, 0.5] # the joint angles it starts at (default its home pose)
//!
//! [ve]
//! kind = "wall"          # or "sphere", "fixture", "boxes" (rapier: a table, a floor in 3-D)
//! stiffness_n_per_m = 1000.0
//! damping_ns_per_m = 0.0
//! gap_m = 0.015
//! radius_m = 0.05
//! friction = 0.0        # Coulomb friction along the wall's or sphere's surface (the boxes' contacts: default 0.3)
//! boxes = 2             # the table's row (kind = "boxes")
//! box_mass_kg = 0.2
//!
//! [hand]
//! push_m = 0.035
//! push_speed_m_s = 0.05
//! slide_m = 0.0          # then along the surface, 1 s after the push ends
//!
//! [link]                 # between the haptic side and the VE (seeded by a top-level `seed`)
//! delay_ms = 0.0         # one-way, each direction
//! loss = 0.0             # the probability a message is lost
//!
//! [safety]               # the run trips beyond these (defaults 200 J and 50 J)
//! energy_budget_j = 200.0
//! channel_budget_j = 50.0
//! ```

use super::scenario::{JointStart, Space, SpaceDevice, SpaceScenario, SpaceVe};
use crate::render::{DriftChoice, VelocityChoice};
use crate::scenario::CpuChoice;
use crate::scenario_file::{device_kind, parse_error, ConfigFileError};
use haptic_driver::rate::DownsampleRule;
use haptic_hal::OutOfRange;
use haptic_ve::Integration;
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpaceFile {
    device: DeviceTable,
    #[serde(default)]
    ve: VeTable,
    #[serde(default)]
    hand: HandTable,
    #[serde(default)]
    safety: SafetyTable,
    #[serde(default)]
    link: LinkTable,
    seed: Option<u64>,
    realtime: Option<bool>,
    ve_cost_ms: Option<f64>,
    rt_priority: Option<u8>,
    cpu: Option<CpuChoice>,
    space: Option<Space>,
    b_ns_per_m: Option<f64>,
    n: Option<u32>,
    period_s: Option<f64>,
    duration_s: Option<f64>,
    downsample: Option<DownsampleRule>,
    ve_integration: Option<Integration>,
    velocity: Option<VelocityChoice>,
    drift_compensation: Option<DriftChoice>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DeviceTable {
    kind: SpaceDevice,
    counts_per_rev: Option<u32>,
    start_rad: Option<Vec<f64>>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct VeTable {
    kind: Option<SpaceVe>,
    stiffness_n_per_m: Option<f64>,
    damping_ns_per_m: Option<f64>,
    gap_m: Option<f64>,
    radius_m: Option<f64>,
    friction: Option<f64>,
    boxes: Option<u32>,
    box_mass_kg: Option<f64>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandTable {
    push_m: Option<f64>,
    push_speed_m_s: Option<f64>,
    slide_m: Option<f64>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkTable {
    delay_ms: Option<f64>,
    loss: Option<f64>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SafetyTable {
    energy_budget_j: Option<f64>,
    channel_budget_j: Option<f64>,
}

/// The multi-axis scenario of a TOML text (the file `shown` in messages), or `None` when its
/// `[device]` is not a multi-axis one (a one-axis scenario:
/// [`parse_scenario`](crate::scenario_file::parse_scenario)'s).
///
/// # Errors
/// [`ConfigFileError::Parse`] with a one-line message at its line and column.
pub fn parse_space_scenario(text: &str, shown: String) -> Result<Option<SpaceScenario>, ConfigFileError> {
    let multi_axis = device_kind(text).is_some_and(|kind| kind.get_ref().parse::<SpaceDevice>().is_ok());
    if !multi_axis {
        return Ok(None);
    }
    let file: SpaceFile = toml::from_str(text).map_err(|e| parse_error(text, shown.clone(), &e))?;
    let mut s = SpaceScenario { device: file.device.kind, ..SpaceScenario::default() };
    s.ve = file.ve.kind.unwrap_or(s.ve);
    let set = |target: &mut f64, value: Option<f64>| {
        if let Some(v) = value {
            *target = v;
        }
    };
    set(&mut s.b_ns_per_m, file.b_ns_per_m);
    set(&mut s.period_s, file.period_s);
    set(&mut s.duration_s, file.duration_s);
    set(&mut s.stiffness_n_per_m, file.ve.stiffness_n_per_m);
    set(&mut s.damping_ns_per_m, file.ve.damping_ns_per_m);
    set(&mut s.gap_m, file.ve.gap_m);
    set(&mut s.radius_m, file.ve.radius_m);
    set(&mut s.push_m, file.hand.push_m);
    set(&mut s.push_speed_m_s, file.hand.push_speed_m_s);
    // the boxes' contacts take the table's friction
    let friction = if s.ve == SpaceVe::Boxes { &mut s.box_friction } else { &mut s.friction };
    set(friction, file.ve.friction);
    set(&mut s.slide_m, file.hand.slide_m);
    set(&mut s.safety.energy_budget_j, file.safety.energy_budget_j);
    set(&mut s.safety.channel_budget_j, file.safety.channel_budget_j);
    set(&mut s.box_mass_kg, file.ve.box_mass_kg);
    set(&mut s.delay_ms, file.link.delay_ms);
    set(&mut s.loss, file.link.loss);
    s.seed = file.seed.unwrap_or(s.seed);
    s.realtime = file.realtime.unwrap_or(s.realtime);
    set(&mut s.ve_cost_ms, file.ve_cost_ms);
    s.rt_priority = file.rt_priority.unwrap_or(s.rt_priority);
    s.cpu = file.cpu.unwrap_or(s.cpu);
    s.boxes = file.ve.boxes.unwrap_or(s.boxes);
    s.n = file.n.unwrap_or(s.n);
    s.space = file.space.unwrap_or(s.space);
    s.downsample = file.downsample.unwrap_or(s.downsample);
    s.integration = file.ve_integration.unwrap_or(s.integration);
    s.counts_per_rev = file.device.counts_per_rev.unwrap_or(s.counts_per_rev);
    if let Some(start) = &file.device.start_rad {
        let message = |e: OutOfRange| ConfigFileError::Parse { path: shown.clone(), message: e.to_string() };
        s.start_rad = Some(JointStart::new(start).map_err(message)?);
    }
    s.velocity = file.velocity.unwrap_or(s.velocity);
    s.drift = file.drift_compensation.unwrap_or(s.drift);
    Ok(Some(s))
}

/// `scenario` as a scenario file ([`parse_space_scenario`] reads it back, equal): every
/// value said, for a recording to carry the run it holds.
#[must_use]
pub fn to_toml(scenario: &SpaceScenario) -> String {
    let s = scenario;
    format!(
        "b_ns_per_m = {:?}\nn = {}\nperiod_s = {:?}\nduration_s = {:?}\nspace = \"{}\"\ndownsample = \"{}\"\nve_integration = \"{}\"\nvelocity = \"{}\"\ndrift_compensation = \"{}\"\nseed = {}\nrealtime = {}\nve_cost_ms = {:?}\nrt_priority = {}\ncpu = {}\n\n[device]\nkind = \"{}\"\ncounts_per_rev = {}\n{}\n[ve]\nkind = \"{}\"\nstiffness_n_per_m = {:?}\ndamping_ns_per_m = {:?}\ngap_m = {:?}\nradius_m = {:?}\nfriction = {:?}\nboxes = {}\nbox_mass_kg = {:?}\n\n[hand]\npush_m = {:?}\npush_speed_m_s = {:?}\nslide_m = {:?}\n\n[safety]\nenergy_budget_j = {:?}\nchannel_budget_j = {:?}\n\n[link]\ndelay_ms = {:?}\nloss = {:?}\n",
        s.b_ns_per_m,
        s.n,
        s.period_s,
        s.duration_s,
        s.space,
        s.downsample,
        s.integration,
        s.velocity,
        s.drift,
        s.seed,
        s.realtime,
        s.ve_cost_ms,
        s.rt_priority,
        match s.cpu {
            CpuChoice::Auto => "\"auto\"".to_owned(),
            CpuChoice::None => "\"none\"".to_owned(),
            CpuChoice::Index(cpu) => cpu.to_string(),
        },
        s.device,
        s.counts_per_rev,
        s.start_rad.map_or_else(String::new, |start| format!("start_rad = {:?}\n", start.as_slice())),
        s.ve,
        s.stiffness_n_per_m,
        s.damping_ns_per_m,
        s.gap_m,
        s.radius_m,
        if s.ve == SpaceVe::Boxes { s.box_friction } else { s.friction },
        s.boxes,
        s.box_mass_kg,
        s.push_m,
        s.push_speed_m_s,
        s.slide_m,
        s.safety.energy_budget_j,
        s.safety.channel_budget_j,
        s.delay_ms,
        s.loss,
    )
}

/// [`parse_space_scenario`] of the file at `path`.
///
/// # Errors
/// [`ConfigFileError::Read`] if it cannot be read, else as [`parse_space_scenario`].
pub fn load_space_scenario(path: &Path) -> Result<Option<SpaceScenario>, ConfigFileError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|source| ConfigFileError::Read { path: shown.clone(), source })?;
    parse_space_scenario(&text, shown)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_sets_what_it_says_and_leaves_the_rest_at_the_defaults() {
        let text = "b_ns_per_m = 30.0\nspace = \"joint\"\nvelocity = \"lowpass:40\"\ndrift_compensation = \"tank:0.3:0.05\"\n[device]\nkind = \"cartesian\"\ncounts_per_rev = 1000\n[ve]\nkind = \"sphere\"\nradius_m = 0.04\nfriction = 0.4\n[hand]\nslide_m = 0.02\n";
        let s = parse_space_scenario(text, "f.toml".into()).unwrap().unwrap();
        let expected = SpaceScenario {
            device: SpaceDevice::Cartesian,
            ve: SpaceVe::Sphere,
            space: Space::Joint,
            b_ns_per_m: 30.0,
            radius_m: 0.04,
            friction: 0.4,
            slide_m: 0.02,
            counts_per_rev: 1000,
            velocity: VelocityChoice::LowPass(40.0),
            drift: "tank:0.3:0.05".parse().unwrap(),
            ..SpaceScenario::default()
        };
        assert_eq!(s, expected);
        assert_eq!(parse_space_scenario("n = 50\n", "f.toml".into()).unwrap(), None);
        assert_eq!(parse_space_scenario("[device]\nkind = \"handle\"\n", "f.toml".into()).unwrap(), None);
    }

    #[test]
    fn a_scenario_written_out_reads_back_equal() {
        let scenarios = [
            SpaceScenario::default(),
            SpaceScenario {
                device: SpaceDevice::Cartesian,
                ve: SpaceVe::Sphere,
                space: Space::Joint,
                b_ns_per_m: 1.0 / 3.0,
                n: 17,
                period_s: 5e-4,
                stiffness_n_per_m: 2500.5,
                damping_ns_per_m: 0.1,
                friction: 0.35,
                box_friction: 0.3,
                boxes: 3,
                box_mass_kg: 0.125,
                delay_ms: 3.0,
                loss: 0.01,
                seed: 11,
                downsample: DownsampleRule::First,
                integration: Integration::Explicit,
                duration_s: 12.25,
                gap_m: 0.01,
                radius_m: 0.03,
                push_m: 0.02,
                push_speed_m_s: 0.04,
                slide_m: 0.015,
                start_rad: None,
                counts_per_rev: 4096,
                velocity: VelocityChoice::LowPass(25.0),
                drift: "tank:0.3:0.05".parse().unwrap(),
                safety: haptic_driver::safety::SafetyLimits {
                    energy_budget_j: 0.5,
                    channel_budget_j: 2.0,
                    ..haptic_driver::safety::SafetyLimits::default()
                },
                realtime: true,
                ve_cost_ms: 2.5,
                rt_priority: 0,
                cpu: CpuChoice::Index(1),
            },
            SpaceScenario { realtime: true, cpu: CpuChoice::None, ..SpaceScenario::default() },
            SpaceScenario { ve: SpaceVe::Boxes, box_friction: 0.45, boxes: 4, ..SpaceScenario::default() },
            SpaceScenario { delay_ms: 12.5, loss: 0.125, seed: 7, ..SpaceScenario::default() },
            SpaceScenario {
                start_rad: Some(JointStart::new(&[2.5, 0.6]).unwrap()),
                ..SpaceScenario::default()
            },
        ];
        for s in scenarios {
            let text = to_toml(&s);
            assert_eq!(parse_space_scenario(&text, "f.toml".into()).unwrap(), Some(s), "{text}");
        }
    }

    #[test]
    fn a_mistake_is_named_at_its_line() {
        let error = |text: &str| parse_space_scenario(text, "f.toml".into()).unwrap_err().to_string();
        let unknown = error("[device]\nkind = \"pantograph\"\n[ve]\nstiffnes = 3.0\n");
        assert!(
            unknown.starts_with("invalid config f.toml: line 4, column 1: unknown field `stiffnes`"),
            "{unknown}"
        );
        let wrong = error("[device]\nkind = \"pantograph\"\n[ve]\nkind = \"detents\"\n");
        assert!(wrong.contains("line 4") && wrong.contains("unknown variant `detents`"), "{wrong}");
        let start = error("[device]\nkind = \"pantograph\"\nstart_rad = [1.0, 2.0, 3.0, 4.0]\n");
        assert_eq!(
            start,
            "invalid config f.toml: start_rad's count of angles = 4 is invalid: must be 1 to 3 joint angles"
        );
    }
}
