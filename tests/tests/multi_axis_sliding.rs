//! Sliding along a surface through the multirate wave scheme, as `haptic run --device …
//! --slide M --surface-friction MU` runs it (`haptic_lab::space`): the hand pushes the end
//! effector into a wall, or a sphere, then moves its reference along the surface (straight
//! across the wall, round the sphere's centre), at the paper's rates (`n = 50`).
//!
//! Judged as a haptics reviewer would: the device stays passive throughout, the end effector
//! stays on the surface and slides at the hand's speed, and the friction coefficient the hand
//! feels (its drag along the slide over its force into the surface, on the true angles) is the
//! surface's own. On a curved surface the scheme adds a drag of its own, which grows with the
//! VE's period; it is measured and bounded here.

use haptic_lab::space::run::{run, SlideReport, SpaceReport};
use haptic_lab::space::scenario::{SpaceDevice, SpaceScenario, SpaceVe};

/// `device` pushed into `ve` of friction `mu`, then sliding `slide_m` along it, for 20 s at
/// `n`.
fn sliding(device: SpaceDevice, ve: SpaceVe, mu: f64, slide_m: f64, n: u32) -> SpaceReport {
    run(&SpaceScenario { device, ve, friction: mu, slide_m, n, duration_s: 20.0, ..SpaceScenario::default() })
        .unwrap()
}

/// The pantograph's workspace takes 40 mm of slide from where the push leaves it (80 mm reach
/// its mechanical stops on the sphere), the Cartesian device's 80 mm.
fn slide_of(device: SpaceDevice) -> f64 {
    match device {
        SpaceDevice::Pantograph => 0.04,
        SpaceDevice::Cartesian => 0.08,
    }
}

/// Passive, on the surface all along, sliding at about the hand's 50 mm/s, and at rest after.
fn assert_slid<'r>(name: &str, r: &'r SpaceReport) -> &'r SlideReport {
    let s = r.slide.as_ref().expect("a slide was asked for");
    eprintln!(
        "{name}: felt friction {:.3} (set {}), drag {:.3} N (SD {:.3}) against {:.3} N, at {:.1} mm/s, touching {:.0} %, lowest true energy {:.2e} J, {}",
        s.felt_friction.unwrap_or(f64::NAN), r.scenario.friction, s.drag_n, s.drag_sd_n, s.normal_n,
        s.speed_m_s * 1e3, s.touching * 100.0, r.min_true_energy_j, r.verdict
    );
    assert!(r.min_true_energy_j > -1e-6, "{name}: the device gave out {:.3e} J", -r.min_true_energy_j);
    assert_eq!((r.verdict, r.stops, r.saturated_ticks), ("stable", 0, 0), "{name}");
    assert_eq!(s.touching, 1.0, "{name}: left the surface");
    assert!((s.speed_m_s - 0.045).abs() < 0.01, "{name}: slid at {:.1} mm/s", s.speed_m_s * 1e3);
    assert!(s.normal_n > 2.0, "{name}: pressed with {:.3} N", s.normal_n);
    s
}

/// Along a flat wall the hand feels the wall's friction, to within 0.03 of its coefficient
/// (the device's own joint friction included: 0.05 N of the Cartesian device's drag at
/// 5 cm/s), from frictionless to `μ = 0.6`, on both devices.
#[test]
fn along_a_wall_the_hand_feels_the_walls_friction() {
    for device in [SpaceDevice::Pantograph, SpaceDevice::Cartesian] {
        for mu in [0.0, 0.3, 0.6] {
            let r = sliding(device, SpaceVe::Wall, mu, slide_of(device), 50);
            let s = assert_slid(&format!("{device} wall, μ = {mu}"), &r);
            let felt = s.felt_friction.unwrap();
            assert!((felt - mu).abs() < 0.03, "{device}, μ = {mu}: felt {felt}");
        }
    }
}

/// Round a sphere (a disc on the pantograph), the hand circling the centre. The wave's steady
/// drift along the normal (`F·T_ve/(2b)`, 5.9 mm here) puts the VE's port on a larger circle
/// than the end effector's; the waves carry velocity, not angle, so the port falls behind round
/// the curve, and the normal it pushes along turns against the slide by some `α`: the hand
/// feels `tan(α + atan μ)`. Frictionless, the scheme's own drag is under 0.05 of the push at
/// `n = 50` and less at `n = 10` (the drift is proportional to `T_ve`). With `μ = 0.3` the hand
/// feels at least the surface's and less than 0.45: measured 0.39 on both devices at `n = 50`
/// (`α ≈ 4.6°`), 0.32 at `n = 10`.
#[test]
fn round_a_sphere_the_scheme_adds_a_drag_that_falls_with_the_ves_period() {
    for device in [SpaceDevice::Pantograph, SpaceDevice::Cartesian] {
        let slide = slide_of(device);
        let at_50 = sliding(device, SpaceVe::Sphere, 0.0, slide, 50);
        let at_10 = sliding(device, SpaceVe::Sphere, 0.0, slide, 10);
        let drag = |r: &SpaceReport, n: &str| {
            assert_slid(&format!("{device} sphere, n = {n}"), r).felt_friction.unwrap()
        };
        let (coarse, fine) = (drag(&at_50, "50"), drag(&at_10, "10"));
        assert!(
            coarse.abs() < 0.05 && fine.abs() < coarse.abs(),
            "{device}: {coarse} at n = 50, {fine} at 10"
        );
        let rough = sliding(device, SpaceVe::Sphere, 0.3, slide, 50);
        let felt = assert_slid(&format!("{device} sphere, μ = 0.3"), &rough).felt_friction.unwrap();
        assert!((0.3..0.45).contains(&felt), "{device}: felt {felt} of 0.3");
    }
}

/// A frictionless line fixture, slid along: the hand feels next to nothing along it (the
/// drag has no normal force to be a coefficient of), and the fixture holds across.
#[test]
fn along_a_line_fixture_the_hand_slides_freely() {
    let r = sliding(SpaceDevice::Cartesian, SpaceVe::Fixture, 0.0, 0.08, 50);
    let s = r.slide.unwrap();
    assert_eq!(s.felt_friction, None);
    assert!(s.drag_n.abs() < 0.1 && (s.speed_m_s - 0.05).abs() < 0.005, "{s:?}");
    assert!(r.min_true_energy_j > -1e-6 && r.verdict == "stable", "{r:?}");
}

/// Asked of the fixture, friction is refused by name; a run too short for its slide too.
#[test]
fn friction_on_the_fixture_and_a_run_shorter_than_its_slide_are_refused() {
    let fixture =
        SpaceScenario { ve: SpaceVe::Fixture, friction: 0.2, ..SpaceScenario::default() }.config::<2>();
    assert!(fixture.unwrap_err().to_string().starts_with("friction = 0.2"));
    // 0.7 s of push, 1 s, 2 s of slide, 1 s: 4.7 s
    let short = SpaceScenario { slide_m: 0.1, duration_s: 4.5, ..SpaceScenario::default() }.config::<2>();
    assert!(short.unwrap_err().to_string().starts_with("duration = 4.5"));
    assert!(SpaceScenario { slide_m: 0.1, duration_s: 4.8, ..SpaceScenario::default() }
        .config::<2>()
        .is_ok());
}

/// With drift compensation (the default tank, `--drift-compensation tank`), the VE's port is
/// pulled towards the end effector as far as the energy the VE dissipated pays. Pushed into a
/// frictionless wall, the implicit spring dissipates too little for that (the tank is spent
/// as it fills, during the impact), and the felt stiffness stays the uncompensated closed
/// form's, within 5 %. A slide along a rough wall (`μ = 0.3`) fills the tank with friction's
/// dissipation, and after it the hand feels the wall's own stiffness, within 1 %; passive
/// throughout, in task space and per joint.
#[test]
fn friction_pays_the_drift_compensation_and_the_hand_then_feels_the_walls_stiffness() {
    use haptic_driver::drift::DriftCompensation;
    use haptic_lab::render::DriftChoice;
    use haptic_lab::space::scenario::Space;
    for device in [SpaceDevice::Pantograph, SpaceDevice::Cartesian] {
        for space in [Space::Task, Space::Joint] {
            let tank = |friction, slide_m| SpaceScenario {
                device,
                space,
                friction,
                slide_m,
                drift: DriftChoice(DriftCompensation::TANK),
                duration_s: 20.0,
                ..SpaceScenario::default()
            };
            let name = format!("{device}, {space}");
            let pushed = run(&tank(0.0, 0.0)).unwrap();
            let ratio = pushed.felt_stiffness_n_per_m / pushed.closed_form_n_per_m;
            eprintln!(
                "{name}, pushed: felt {:.1} N/m ({ratio:.3} of the closed form)",
                pushed.felt_stiffness_n_per_m
            );
            assert!((ratio - 1.0).abs() < 0.05 && pushed.min_true_energy_j > -1e-6, "{name}: {pushed:?}");
            let slid = run(&tank(0.3, slide_of(device))).unwrap();
            assert_slid(&format!("{name}, slid with the tank"), &slid);
            let felt = slid.felt_stiffness_n_per_m;
            eprintln!(
                "{name}, slid: felt {felt:.1} N/m of K = 1000 (closed form without the tank {:.1})",
                slid.closed_form_n_per_m
            );
            assert!((felt / 1000.0 - 1.0).abs() < 0.01, "{name}: felt {felt}");
        }
    }
}
