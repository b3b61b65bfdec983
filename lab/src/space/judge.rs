//! A multi-axis recording judged again: the scenario it carries (`scenario.toml`, the
//! scenario file of the run) placed as the run placed it (the module `layout`), and every
//! recorded control step fed to the same measurement (the module `meter`), so the felt
//! stiffness, the ripple, the slide's drag and the verdict are recomputed from the file.
//!
//! Two figures are not in the steps: the energy at the end is the last step's (the run's
//! own adds the displacement after it), and the mechanical stops the simulator counted are
//! the run's summary's (`stops`, 0 without one). Only a recording with ground truth (made
//! on the simulator: true angles, velocities and the hand's torques) can be judged so.

use super::file::parse_space_scenario;
use super::layout::{self, Layout, Place};
use super::meter::{Ended, Meter, Probe};
use super::run::SpaceReport;
use super::scenario::{SpaceDevice, SpaceScenario};
use crate::judge::SCENARIO_ATTACHMENT;
use haptic_driver::axes::Vector;
use haptic_driver::energy::EnergySample;
use haptic_hal::axes::JointTruth;
use haptic_hal::kinematics::Kinematics;
use haptic_logger::axes::Surface;
use haptic_logger::axes::{JOINTS, TASK};
use haptic_logger::channels::ENERGY;
use haptic_logger::messages::EnergyMessage;
use haptic_logger::read::Recording;
use haptic_ve::space::{Contact, SpatialEnvironment};
use serde_json::Value;

/// Whether `recording` is a multi-axis one.
#[must_use]
pub fn is_multi_axis(recording: &Recording) -> bool {
    recording.has_messages(JOINTS.topic)
}

/// The scenario a multi-axis recording carries.
///
/// # Errors
/// A one-line message when it carries none, or one that does not parse.
pub fn scenario(recording: &Recording) -> Result<SpaceScenario, String> {
    let text = recording
        .attachment(SCENARIO_ATTACHMENT)
        .ok_or_else(|| format!("the recording has no {SCENARIO_ATTACHMENT} to judge it by"))?;
    let text = std::str::from_utf8(text).map_err(|_| format!("{SCENARIO_ATTACHMENT} is not UTF-8"))?;
    parse_space_scenario(text, SCENARIO_ATTACHMENT.into())
        .map_err(|e| e.to_string())?
        .ok_or_else(|| format!("{SCENARIO_ATTACHMENT} is not a multi-axis scenario"))
}

/// The report of a recorded multi-axis run, recomputed from its steps (see the module's
/// notes).
///
/// # Errors
/// A one-line message when the recording carries no valid scenario, holds steps without
/// ground truth, or a step that does not read.
pub fn judge(recording: &Recording) -> Result<SpaceReport, String> {
    let scenario = scenario(recording)?;
    let stops = recording
        .metadata()
        .get("summary")
        .and_then(|summary| summary.get("stops"))
        .and_then(|stops| stops.parse().ok())
        .unwrap_or(0);
    let error = |e: super::run::SpaceError| format!("{SCENARIO_ATTACHMENT}: {e}");
    match scenario.device {
        SpaceDevice::Pantograph => {
            let (params, start, push) = layout::pantograph(&scenario);
            let placed = layout::layout(&scenario, params.kinematics, &start, push).map_err(error)?;
            let replay = Replay { recording, scenario: &scenario, placed, stops };
            layout::environment(&scenario, (placed.start, placed.push), replay).map_err(error)?
        }
        SpaceDevice::Cartesian => {
            let (params, start, push) = layout::cartesian(&scenario);
            let placed = layout::layout(&scenario, params.kinematics, &start, push).map_err(error)?;
            let replay = Replay { recording, scenario: &scenario, placed, stops };
            layout::environment(&scenario, (placed.start, placed.push), replay).map_err(error)?
        }
    }
}

/// The figures of `judged` that the run's own `summary` (a recording's metadata) says
/// otherwise, by their path (`slide.drag_n`), beside what the summary says: none, when the
/// recording holds the run. The energy at the end and the stops are left out (see the
/// module's notes), and so is a figure the summary does not hold.
#[must_use]
pub fn differences(
    judged: &SpaceReport,
    summary: &std::collections::BTreeMap<String, String>,
) -> Vec<(String, String, String)> {
    let Ok(value) = serde_json::to_value(judged) else {
        return vec![("report".into(), String::new(), String::new())];
    };
    haptic_logger::flat::flatten(&value)
        .into_iter()
        .filter(|(key, _)| !(key.starts_with("energy.") || key == "stops"))
        .filter_map(|(key, figure)| {
            let said = summary.get(&key)?;
            (*said != figure).then(|| (key, figure, said.clone()))
        })
        .collect()
}

/// A recording waiting for its environment to be judged against.
struct Replay<'a, K, const N: usize> {
    recording: &'a Recording,
    scenario: &'a SpaceScenario,
    placed: Layout<K, N>,
    stops: u64,
}

impl<K: Kinematics<N, N> + Copy, const N: usize> Place<N> for Replay<'_, K, N> {
    type Out = Result<SpaceReport, String>;

    fn place<E, D, C>(
        self,
        _environment: E,
        probe: Probe<D, C, N>,
        _surface: Surface,
        reach_m: f64,
    ) -> Self::Out
    where
        E: SpatialEnvironment<N>,
        D: Fn(&Vector<N>) -> f64,
        C: Fn(&Vector<N>) -> Option<Contact<N>>,
    {
        let placed = &self.placed;
        let impedance = *placed.config.impedance.matrix();
        let mut meter =
            Meter::new((placed.kinematics, self.scenario, placed.hand), probe, reach_m, impedance);
        let mut ended = Ended::before_start(self.stops);
        let steps = self.recording.topic(JOINTS.topic).zip(self.recording.topic(TASK.topic));
        for (tick, ((joints, task), energy)) in steps.zip(self.recording.topic(ENERGY.topic)).enumerate() {
            let tick = tick as u64;
            let at = |what: &str| format!("step {tick}: {what}");
            let truth = JointTruth {
                angle_rad: vector(&joints.value, "true_angle_rad")
                    .ok_or_else(|| at("no ground truth (a device without it cannot be judged so)"))?,
                velocity_rad_s: vector(&joints.value, "true_velocity_rad_s")
                    .ok_or_else(|| at("no true velocity"))?,
                hand_torque_nm: vector(&joints.value, "hand_torque_nm")
                    .ok_or_else(|| at("no hand torque"))?,
                motor_torque_nm: vector(&joints.value, "torque_nm").ok_or_else(|| at("no torque"))?,
            };
            let force_n =
                Vector::<N>::from(vector(&task.value, "force_n").ok_or_else(|| at("no task-space force"))?);
            let energy: EnergyMessage =
                serde_json::from_value(energy.value).map_err(|e| at(&format!("/energy: {e}")))?;
            let true_j = Some(energy.device_true_j).filter(|j| j.is_finite());
            meter.add(tick, &truth, &force_n, true_j);
            let saturated = joints.value.get("saturated").and_then(Value::as_bool) == Some(true);
            let manipulability = task.value.get("manipulability").and_then(Value::as_f64).unwrap_or(f64::NAN);
            let energy = EnergySample {
                device_j: energy.device_j,
                estimate_j: energy.device_estimate_j,
                true_j,
                ve_j: energy.ve_j,
                transform_j: energy.transform_j,
                hold_j: energy.hold_j,
            };
            ended.after(tick, saturated, manipulability, energy);
        }
        if ended.ticks == 0 {
            return Err("the recording holds no control step".into());
        }
        Ok(meter.finish(ended))
    }
}

/// The `N` numbers of the array `key` of `value`, if it holds them.
fn vector<const N: usize>(value: &Value, key: &str) -> Option<[f64; N]> {
    let array = value.get(key)?.as_array()?;
    if array.len() != N {
        return None;
    }
    let mut out = [0.0; N];
    for (slot, x) in out.iter_mut().zip(array) {
        *slot = x.as_f64()?;
    }
    Some(out)
}
