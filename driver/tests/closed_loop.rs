//! The wave scheme in closed loop with the simulated handle and the paper's wall, inside the
//! driver crate: the hand pushes into the wall and rests there. What the loop must show (the
//! paper's Sec. V as the README measures it): a stable contact, a wall the hand feels at a fraction of its
//! commanded stiffness (37 of 100 N·m/rad at b = 1.5), no energy generated, and every step's
//! power identity `f·ẋ = (u_l² − v_l²)/2`, so a sign error in a wave variable is caught here
//! and not only by the workspace's paper tests.

use haptic_driver::classify::StabilityCriteria;
use haptic_driver::runner::VirtualTimeRunner;
use haptic_driver::scheme::SchemeConfig;
use haptic_driver::summary::SummarySink;
use haptic_driver::telemetry::Recorder;
use haptic_driver::ve::VirtualWall;
use haptic_hal::VirtualClock;
use haptic_sim::SimHandle;

#[test]
fn the_hand_rests_against_the_wave_rendered_wall_and_the_energy_balance_closes() {
    let config = SchemeConfig::paper();
    let wall = VirtualWall::paper();
    let runner = VirtualTimeRunner::for_duration(config.period_ns, 3.0);
    let clock = VirtualClock::new();
    let mut handle =
        SimHandle::builder().initial_angle_rad(core::f64::consts::FRAC_PI_2 - 0.05).build(&clock);
    let mut summary = SummarySink::new(&config, &wall, runner.ticks());
    let mut recording = Recorder::with_capacity(3000, 100);
    let outcome = config
        .build(
            wall,
            RunOn { runner, clock: &clock, handle: &mut handle, sink: (&mut summary, &mut recording) },
        )
        .expect("no fault");
    assert_eq!(outcome.ticks, 3000);
    assert!(!handle.is_enabled(), "the runner disables the motor at the end");
    let s = summary.finish(&StabilityCriteria::default());
    assert_eq!(s.verdict, "stable", "{s:?}");
    let felt = s.felt_stiffness_nm_per_rad.expect("in contact");
    assert!((30.0..45.0).contains(&felt), "felt {felt} N·m/rad (37 expected)");
    assert!((0.005..0.03).contains(&s.steady_penetration_rad), "{s:?}");
    assert!(s.steady_force_nm > 0.3, "the hand's push is held: {s:?}");
    assert!(s.device_energy_min_j > -1e-3, "{s:?}");
    // the power identity, step by step, from the recorded waves
    for t in &recording.ticks {
        let wave = t.wave.expect("a wave scheme records its waves");
        let power = t.force_nm * t.velocity_rad_s;
        let identity = 0.5 * (wave.u * wave.u - wave.v * wave.v);
        assert!(
            (power - identity).abs() <= 1e-9 * (1.0 + power.abs()),
            "step {}: {power} vs {identity}",
            t.tick
        );
    }
    // the ledger against sums taken independently of it
    let e = recording.ticks.last().unwrap().energy;
    let ve: f64 = recording.ve.iter().map(|u| u.ve.work_j).sum();
    let sampled: f64 = recording.ticks.iter().map(|t| t.force_nm * t.velocity_rad_s * 1e-3).sum();
    assert!((e.ve_j - ve).abs() < 1e-12 && (e.transform_j - (sampled - ve)).abs() < 1e-9, "{e:?}");
    assert!(recording.events.iter().any(|e| e.event == haptic_driver::telemetry::RunEvent::ContactBegin));
}

/// Runs a scheme's halves on a handle in virtual time.
struct RunOn<'a, 'c, S> {
    runner: VirtualTimeRunner,
    clock: &'c VirtualClock,
    handle: &'a mut SimHandle<&'c VirtualClock>,
    sink: S,
}

impl<S: haptic_driver::telemetry::TelemetrySink> haptic_driver::scheme::SchemeVisitor for RunOn<'_, '_, S> {
    type Output = Result<haptic_driver::runner::RunOutcome, haptic_driver::runner::RunError>;
    fn visit<H, V>(mut self, mut haptic: H, mut ve: V) -> Self::Output
    where
        H: haptic_driver::scheme::HapticHalf,
        V: haptic_driver::scheme::VeHalf<Up = H::Up, Down = H::Down>,
    {
        self.runner.run(self.handle, self.clock, &mut haptic, &mut ve, &mut self.sink)
    }
}
