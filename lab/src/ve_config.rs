//! One configuration at both ends of a wire: the haptic side sends the VE what to render, and
//! the VE renders exactly that or refuses it.
//!
//! The hello carries what both halves must agree on and the haptic side's own options that
//! change what the VE receives (scheme, T, n, b, damping, downsampling rule, velocity
//! estimator). What only the VE half runs travels as text ahead of the hello
//! ([`haptic_wire::config`]): the scenario file's VE part, in TOML, with every key explicit
//! (`ve_integration`, `drift_compensation`, the VE's faults, `[wall]`, `[ve]`). A VE written in
//! another language parses it with any TOML reader and refuses what it cannot render, naming
//! the key. `haptic serve-ve` serves any environment of the library this way, validated by the
//! same rules as a scenario file; what a run records and summarizes is then what the VE
//! rendered.
//!
//! Why the host sends it rather than the VE announcing its own: one file describes the run, on
//! the side that records it, and a VE server serves any number of configurations one after
//! the other without being restarted.

use crate::environment::{VeParams, WallParams};
use crate::render::DriftChoice;
use crate::scenario::{Fault, FaultKind, Resolved, Scenario};
use haptic_driver::link::{Bytes, Refusal, REASON_LEN};
use haptic_ve::Integration;
use haptic_wire::Hello;
use serde::{Deserialize, Serialize};

/// What the VE half renders, as the configuration text carries it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VeConfig {
    /// Where the VE evaluates its spring.
    pub ve_integration: Integration,
    /// The wave VE's drift compensation.
    pub drift_compensation: DriftChoice,
    /// Faults the VE injects (`nan-ve` only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<Fault>,
    /// The wall (and the block's face and contact).
    pub wall: WallParams,
    /// The environment.
    pub ve: VeParams,
}

impl VeConfig {
    /// What the VE half of `resolved` renders.
    #[must_use]
    pub fn of(resolved: &Resolved) -> Self {
        let s = &resolved.scenario;
        Self {
            ve_integration: resolved.scheme.integration,
            drift_compensation: DriftChoice(resolved.scheme.drift),
            faults: s.faults.iter().filter(|f| f.kind == FaultKind::NanVe).copied().collect(),
            wall: s.wall,
            ve: s.ve.clone(),
        }
    }

    /// As the text the wire carries.
    #[must_use]
    pub fn to_text(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| unreachable!("a VE configuration serializes: {e}"))
    }
}

/// Why a VE refuses a configuration, as the wire carries it.
fn refused(reason: &str) -> Refusal {
    Refusal::Config { reason: Bytes::<REASON_LEN>::truncated(reason) }
}

/// The scenario a VE serves for `hello` and the configuration text that came with it: the
/// hello's scheme, rates and haptic-side options, the text's environment; validated as a
/// scenario file is.
///
/// # Errors
/// The refusal to answer with: [`Refusal::Invalid`] for a bad scheme parameter in the hello,
/// [`Refusal::Config`] naming the key for a configuration this VE cannot render.
pub fn scenario_for(hello: &Hello, text: &[u8]) -> Result<Resolved, Refusal> {
    let scheme = haptic_remote::scheme_config(hello).map_err(|parameter| Refusal::Invalid { parameter })?;
    let text = std::str::from_utf8(text).map_err(|_| refused("the configuration is not UTF-8"))?;
    let config: VeConfig = toml::from_str(text).map_err(|e: toml::de::Error| {
        // the message's first line names the key; the rest quotes the text
        refused(e.message().lines().next().unwrap_or("unreadable"))
    })?;
    if let Some(fault) = config.faults.iter().find(|f| f.kind != FaultKind::NanVe) {
        return Err(refused(&format!("faults: a VE injects nan-ve only, not {:?}", fault.kind)));
    }
    let scenario = Scenario {
        scheme: scheme.kind,
        period_s: scheme.period_s(),
        n: hello.n,
        b: hello.b,
        damping_nms_per_rad: scheme.damping_nms_per_rad,
        downsample: scheme.downsample,
        ve_integration: Some(config.ve_integration),
        drift_compensation: config.drift_compensation,
        faults: config.faults,
        wall: config.wall,
        ve: config.ve,
        ..Scenario::default()
    };
    let mut resolved = scenario.resolve().map_err(|e| refused(&e.to_string()))?;
    // the estimator as the hello names it (its noise bound already in rad)
    resolved.scheme.velocity = scheme.velocity;
    Ok(resolved)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn resolved(toml: &str) -> Resolved {
        let scenario: Scenario = toml::from_str(toml).unwrap();
        scenario.resolve().unwrap()
    }

    fn hello(r: &Resolved, text: &str) -> Hello {
        let mut hello = crate::remote::hello(r, Some(1.0), 0, 500, 0);
        hello.config_len = text.len() as u16;
        hello
    }

    #[test]
    fn what_the_ve_serves_is_what_the_haptic_side_asked_for() {
        for file in [
            "",
            "drift_compensation = \"tank:0.15:0.02\"\nvelocity = \"foaw:16\"\ndownsample = \"first\"",
            "scheme = \"conventional\"\ndamping_nms_per_rad = 2.0\n[wall]\nstiffness_nm_per_rad = 1000.0",
            "[ve]\nkind = \"detents\"\ncount = 24",
            "[ve]\nkind = \"rapier-boxes\"",
            "period_s = 0.002\nn = 20\nb = 0.8\nve_integration = \"explicit\"",
            "scheme = \"single-rate\"\nperiod_s = 0.0005",
            "faults = [{ kind = \"nan-ve\", at_s = 1.0 }, { kind = \"motor\", at_s = 2.0 }]",
        ] {
            let asked = resolved(file);
            let text = VeConfig::of(&asked).to_text();
            let served = scenario_for(&hello(&asked, &text), text.as_bytes()).unwrap();
            assert_eq!(VeConfig::of(&served), VeConfig::of(&asked), "{file}\n{text}");
            // single-rate runs the VE every period whatever n says: the hello carries 1
            assert_eq!(served.scheme.effective_n(), asked.scheme.effective_n(), "{file}");
            let asked_scheme = haptic_driver::scheme::SchemeConfig { n: served.scheme.n, ..asked.scheme };
            assert_eq!(served.scheme, asked_scheme, "{file}");
        }
    }

    #[test]
    fn a_configuration_the_ve_cannot_render_is_refused_naming_the_key() {
        let asked = resolved("");
        let text = VeConfig::of(&asked).to_text();
        let reason = |text: &str| match scenario_for(&hello(&asked, text), text.as_bytes()) {
            Err(Refusal::Config { reason }) => reason.as_str().to_owned(),
            other => panic!("{other:?}"),
        };
        let negative = text.replace("stiffness_nm_per_rad = 100.0", "stiffness_nm_per_rad = -1.0");
        assert!(reason(&negative).contains("stiffness"), "{}", reason(&negative));
        let unknown = text.replace("[ve]\nkind = \"wall\"", "[ve]\nkind = \"lava\"");
        assert!(reason(&unknown).contains("lava"), "{}", reason(&unknown));
        let extra = format!("color = \"red\"\n{text}");
        assert!(reason(&extra).contains("color"), "{}", reason(&extra));
        let motor = format!("faults = [{{ kind = \"motor\", at_s = 1.0 }}]\n{text}");
        assert!(reason(&motor).contains("nan-ve only"), "{}", reason(&motor));
        assert!(reason("ve_integration = \"implicit\"").contains("missing"), "{}", reason("x"));
        let bad_b = Hello { b: -1.0, ..hello(&asked, &text) };
        assert_eq!(
            scenario_for(&bad_b, text.as_bytes()).map(|_| ()),
            Err(Refusal::Invalid { parameter: haptic_driver::link::Parameter::Impedance })
        );
    }
}
