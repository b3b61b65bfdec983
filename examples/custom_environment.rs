//! Bring your own virtual environment: a viscoelastic surface (a standard linear solid) that
//! creeps under a steady push, written against `haptic_ve::Environment` and rendered by
//! the paper's wave scheme and by the single-rate reference on the simulated device.
//!
//! `cargo run -p haptic-tests --example custom_environment`
//!
//! The surface at `θ_s` pushes back with `f = K₁·p + K₂·(p − q)` while the penetration
//! `p = θ − θ_s` is positive: a spring `K₁` in parallel with a Maxwell element, a spring `K₂` in
//! series with a damper `D` whose extension `q` relaxes as `D·q̇ = K₂·(p − q)`. It stores
//! `K₁·p²/2 + K₂·(p − q)²/2`. Evaluated at the end of the step (backward Euler, `q` included)
//! it is passive; the environment only writes its trial step (`force`), how a step commits
//! (`advance`) and its energy: the wave port's loop is solved by the driver's generic solver.

use haptic_analysis::classify::StabilityCriteria;
use haptic_analysis::summary::{RunSummary, SummarySink};
use haptic_driver::runner::VirtualTimeRunner;
use haptic_driver::scheme::{HapticHalf, SchemeConfig, SchemeKind, SchemeVisitor, VeHalf};
use haptic_hal::VirtualClock;
use haptic_sim::SimHandle;
use haptic_ve::{Environment, EnvironmentState, Step};

/// The viscoelastic surface.
#[derive(Clone, Copy, Debug)]
struct Viscoelastic {
    surface_rad: f64,
    k1: f64,
    k2: f64,
    damper: f64,
    /// The Maxwell element's damper extension `q`, rad.
    creep_rad: f64,
}

impl Viscoelastic {
    /// `q` at the end of a step whose penetration ends at `p`.
    fn creep_after(&self, p: f64, dt: f64) -> f64 {
        if p <= 0.0 {
            // out of contact the element relaxes towards zero
            return self.damper * self.creep_rad / (self.damper + self.k2 * dt);
        }
        (self.damper * self.creep_rad / dt + self.k2 * p) / (self.damper / dt + self.k2)
    }
}

impl Environment for Viscoelastic {
    fn name(&self) -> &'static str {
        "viscoelastic"
    }

    fn force(&self, position_rad: f64, velocity_rad_s: f64, step: Step) -> f64 {
        let p = position_rad + velocity_rad_s * step.lookahead_s - self.surface_rad;
        if p <= 0.0 {
            return 0.0;
        }
        let q = self.creep_after(p, step.duration_s);
        (self.k1 * p + self.k2 * (p - q)).max(0.0)
    }

    fn advance(&mut self, position_rad: f64, velocity_rad_s: f64, _force_nm: f64, step: Step) {
        let p = position_rad + velocity_rad_s * step.lookahead_s - self.surface_rad;
        self.creep_rad = self.creep_after(p, step.duration_s);
    }

    fn stored_energy(&self, position_rad: f64) -> f64 {
        let p = (position_rad - self.surface_rad).max(0.0);
        let stretch = p - self.creep_rad;
        0.5 * (self.k1 * p * p + self.k2 * stretch * stretch)
    }

    fn penetration(&self, position_rad: f64) -> f64 {
        (position_rad - self.surface_rad).max(0.0)
    }

    fn surface_stiffness(&self) -> Option<f64> {
        Some(self.k1 + self.k2)
    }

    fn state(&self) -> EnvironmentState {
        EnvironmentState { surface_rad: Some(self.surface_rad), ..EnvironmentState::default() }
    }

    fn reset(&mut self, _position_rad: f64) {
        self.creep_rad = 0.0;
    }
}

/// Runs whichever halves the configuration selects on the simulated handle, pushed with the
/// paper's 0.5 N·m from 0.2 rad outside the surface for 10 s.
struct OnSim<'a>(&'a mut SummarySink, f64);

impl SchemeVisitor for OnSim<'_> {
    type Output = ();
    fn visit<H: HapticHalf, V: VeHalf<Up = H::Up, Down = H::Down>>(self, mut haptic: H, mut ve: V) {
        let clock = VirtualClock::new();
        let mut handle = SimHandle::builder().initial_angle_rad(self.1 - 0.2).build(&clock);
        let runner = VirtualTimeRunner::for_duration(1_000_000, 10.0);
        runner
            .run(&mut handle, &clock, &mut haptic, &mut ve, self.0)
            .expect("the simulated device does not fault");
    }
}

fn render(kind: SchemeKind, surface: Viscoelastic) -> RunSummary {
    let mut config = SchemeConfig::paper();
    config.kind = kind;
    let mut summary = SummarySink::new(&config, &surface, 10_000);
    config.build(surface, OnSim(&mut summary, surface.surface_rad));
    summary.finish(&StabilityCriteria::default())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let surface = Viscoelastic {
        surface_rad: core::f64::consts::FRAC_PI_2,
        k1: 40.0,
        k2: 60.0,
        damper: 20.0,
        creep_rad: 0.0,
    };
    for kind in [SchemeKind::Wave, SchemeKind::SingleRate] {
        let s = render(kind, surface);
        println!(
            "{:<12} {}: {} ; penetration {:.1} mrad, felt stiffness {}, ripple {:.3} N·m, device energy min {:.4} J, VE dissipated {:.4} J",
            s.rendered.scheme.name(),
            s.rendered.environment,
            s.judgement.verdict,
            s.contact.steady_penetration_rad * 1e3,
            s.contact.felt_stiffness_nm_per_rad.map_or_else(|| "—".into(), |k| format!("{k:.1} N·m/rad")),
            s.force.torque_ripple_sd_nm,
            s.passivity_energy_min_j(),
            s.energy.ve_dissipated_j,
        );
        if kind == SchemeKind::Wave && !(s.judgement.stable && s.energy.ve_dissipated_j >= 0.0) {
            return Err("the wave scheme did not render the surface stably and passively".into());
        }
    }
    Ok(())
}
