//! The control step allocates nothing, whatever the environment: a whole virtual-time run
//! (haptic half, link, VE half with the generic solver, energy ledger) under a counting
//! allocator, once the halves and the device are built.

use haptic_driver::drift::DriftCompensation;
use haptic_driver::rate::DownsampleRule;
use haptic_driver::runner::VirtualTimeRunner;
use haptic_driver::scheme::{HapticHalf, SchemeConfig, SchemeKind, SchemeVisitor, VeHalf};
use haptic_driver::telemetry::NullSink;
use haptic_hal::VirtualClock;
use haptic_sim::SimHandle;
use haptic_ve::{Block, BlockParams, Detents, FrictionField, Library, Spring, VirtualWall};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// Whether this thread's allocations are counted: the run's thread only, not the test
    /// harness's others.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations during the run itself.
struct Counted<'a>(&'a VirtualClock);

impl SchemeVisitor for Counted<'_> {
    type Output = u64;
    fn visit<H: HapticHalf, V: VeHalf<Up = H::Up, Down = H::Down>>(self, mut haptic: H, mut ve: V) -> u64 {
        let mut handle =
            SimHandle::builder().initial_angle_rad(core::f64::consts::FRAC_PI_2 - 0.05).build(self.0);
        let runner = VirtualTimeRunner::for_duration(1_000_000, 2.0);
        ALLOCATIONS.store(0, Ordering::Relaxed);
        COUNTING.with(|c| c.set(true));
        let outcome = runner.run(&mut handle, self.0, &mut haptic, &mut ve, &mut NullSink);
        COUNTING.with(|c| c.set(false));
        assert!(outcome.is_ok());
        ALLOCATIONS.load(Ordering::Relaxed)
    }
}

#[test]
fn no_scheme_allocates_in_its_steps_with_any_environment() {
    let environments: [Library; 5] = [
        VirtualWall::paper().into(),
        Detents::new(12, 0.1, 0.0, 0.0).unwrap().into(),
        Block::new(BlockParams::default()).unwrap().into(),
        FrictionField::new(0.2, 0.1).unwrap().into(),
        Spring::new(1.6, 5.0, 0.05).unwrap().into(),
    ];
    let mut configs: Vec<SchemeConfig> =
        SchemeKind::ALL.iter().map(|&kind| SchemeConfig { kind, ..SchemeConfig::paper() }).collect();
    // each scheme's options that add state to the step: tdpa's cap, the low-pass rule, the tank
    let tdpa = SchemeConfig { kind: SchemeKind::Tdpa, ..SchemeConfig::paper() };
    configs.push(tdpa.with_max_pc_damping(1.0).unwrap());
    configs.push(SchemeConfig { downsample: DownsampleRule::Lowpass, ..SchemeConfig::paper() });
    configs.push(SchemeConfig::paper().with_drift_compensation(DriftCompensation::TANK).unwrap());
    for config in configs {
        for environment in environments {
            if config.check_drift_compensation(&environment).is_err() {
                continue;
            }
            let clock = VirtualClock::new();
            let allocations = config.build(environment, Counted(&clock));
            assert_eq!(allocations, 0, "{config:?} with {environment:?}");
        }
    }
}

/// A 2-s pantograph run against a wall through `halves`, counting allocations; whether the
/// run reached the wall, and the count.
fn pantograph_run_allocations<H, V>(
    halves: impl FnOnce(&haptic_driver::axes::AxesConfig<2>) -> (H, V),
) -> (bool, u64)
where
    H: haptic_driver::axes::AxesHaptic<2, 2>,
    V: haptic_driver::axes::AxesVe<2>,
{
    use haptic_driver::axes::{AxesConfig, AxesRunner};
    use haptic_sim::pantograph::{PantographParams, SimPantograph};
    use haptic_sim::task_hand::TaskHand;

    let clock = VirtualClock::new();
    let params = PantographParams::default();
    let hand = TaskHand::pushing([0.0, 1.0], 0.05, 0.03);
    let mut device = SimPantograph::new(&clock, params, hand, params.kinematics.home()).unwrap();
    let config = AxesConfig::paper(10.0).unwrap();
    let (mut haptic, mut ve) = halves(&config);
    let mut deepest_m = 0.0_f64;
    ALLOCATIONS.store(0, Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    let outcome =
        AxesRunner::new(config.period_ns, 2_000).run(&mut device, &clock, &mut haptic, &mut ve, |tick| {
            deepest_m = deepest_m.max(tick.position_m.y - 0.11);
        });
    COUNTING.with(|c| c.set(false));
    (outcome.is_ok() && deepest_m > 0.0, ALLOCATIONS.load(Ordering::Relaxed))
}

/// A rough wall 10 mm above the pantograph's home.
fn wall() -> haptic_ve::space::HalfSpace<2> {
    use haptic_driver::axes::Vector;
    haptic_ve::space::HalfSpace::new(Vector::<2>::new(0.0, 0.11), Vector::<2>::new(0.0, -1.0), 1000.0, 0.0)
        .and_then(|wall| wall.with_friction(0.3))
        .unwrap()
}

#[test]
fn the_task_space_step_allocates_nothing() {
    use haptic_driver::axes::{TaskHaptic, TaskVe};
    use haptic_driver::drift::DriftCompensation;
    let linkage = haptic_hal::kinematics::FiveBar::haply_like();
    for drift in [DriftCompensation::Off, DriftCompensation::TANK] {
        let (reached, allocations) = pantograph_run_allocations(|config| {
            (TaskHaptic::new(linkage, config), TaskVe::new(wall(), config).with_drift_compensation(drift))
        });
        assert!(reached, "the run reached the wall");
        assert_eq!(allocations, 0, "{drift:?}");
    }
}

#[test]
fn the_joint_space_step_allocates_nothing() {
    use haptic_driver::axes::{AxesConfig, Impedance, JointHaptic, JointVe, Matrix};
    let linkage = haptic_hal::kinematics::FiveBar::haply_like();
    let (reached, allocations) = pantograph_run_allocations(|config| {
        let joint = AxesConfig {
            impedance: Impedance::new(Matrix::<2>::new(0.05, 0.01, 0.01, 0.04)).unwrap(),
            ..*config
        };
        let ve = JointVe::new(linkage, wall(), &joint);
        (
            JointHaptic::new(linkage, &joint),
            ve.with_drift_compensation(haptic_driver::drift::DriftCompensation::TANK),
        )
    });
    assert!(reached, "the run reached the wall");
    assert_eq!(allocations, 0);
}
