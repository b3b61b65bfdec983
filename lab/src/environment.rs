//! The virtual environment a run renders: the `[ve]` table of a scenario (which `--ve NAME`
//! and its flags set), and the environment built from them.

use haptic_driver::OutOfRange;
use haptic_ve::{Block, BlockParams, Detents, FrictionField, Library, Spring, VirtualWall};
use haptic_ve_rapier::{Boxes, BoxesParams};
use serde::{Deserialize, Serialize};

/// Every environment a run can render: the driver's library and the rapier2d world.
pub type Environment = Library<Boxes>;

/// The virtual wall's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WallParams {
    /// Surface angle θ_w, rad. Default π/2 (90°).
    pub surface_rad: f64,
    /// Stiffness K, N·m/rad. Default 100.
    pub stiffness_nm_per_rad: f64,
    /// Damping D, N·m·s/rad. Default 0.5.
    pub damping_nms_per_rad: f64,
}

impl Default for WallParams {
    fn default() -> Self {
        Self {
            surface_rad: core::f64::consts::FRAC_PI_2,
            stiffness_nm_per_rad: 100.0,
            damping_nms_per_rad: 0.5,
        }
    }
}

/// Which environment, with its parameters: the `[ve]` table (`kind = "block"`, then the
/// kind's fields). The wall takes its parameters from the `[wall]` table, and the block its
/// face's rest angle and its contact's stiffness and damping from there too.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum VeParams {
    /// The paper's wall (default).
    #[default]
    Wall,
    /// Detents: a periodic potential.
    Detents(DetentParams),
    /// A movable block the handle pushes.
    Block(BlockVeParams),
    /// A viscous and Coulomb friction field.
    Friction(FrictionParams),
    /// A spring to a set point.
    Spring(SpringParams),
    /// A lever in a rapier2d world of boxes under gravity.
    RapierBoxes(BoxesParams),
}

/// The environments' names, as `--ve` takes them.
pub const NAMES: [&str; 6] = ["wall", "detents", "block", "friction", "spring", "rapier-boxes"];

/// Detents' parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetentParams {
    /// Detents per revolution. Default 12.
    pub count: u32,
    /// Peak torque between notches, N·m. Default 0.1.
    pub torque_nm: f64,
    /// The angle of a notch, rad. Default π/2.
    pub phase_rad: f64,
    /// Damping, N·m·s/rad. Default 0.
    pub damping_nms_per_rad: f64,
}

impl Default for DetentParams {
    fn default() -> Self {
        Self { count: 12, torque_nm: 0.1, phase_rad: core::f64::consts::FRAC_PI_2, damping_nms_per_rad: 0.0 }
    }
}

/// The block's own parameters (its rest angle and contact come from `[wall]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BlockVeParams {
    /// Inertia about the pivot, kg·m². Default 0.01.
    pub mass_kg_m2: f64,
    /// Spring to its rest angle, N·m/rad. Default 5.
    pub spring_nm_per_rad: f64,
    /// Viscous friction with the ground, N·m·s/rad. Default 0.05.
    pub viscous_nms_per_rad: f64,
    /// Coulomb friction with the ground, N·m. Default 0.1.
    pub coulomb_nm: f64,
}

impl Default for BlockVeParams {
    fn default() -> Self {
        let p = BlockParams::default();
        Self {
            mass_kg_m2: p.mass_kg_m2,
            spring_nm_per_rad: p.ground_stiffness_nm_per_rad,
            viscous_nms_per_rad: p.viscous_nms_per_rad,
            coulomb_nm: p.coulomb_nm,
        }
    }
}

/// The friction field's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrictionParams {
    /// Viscous coefficient, N·m·s/rad. Default 0.2.
    pub viscous_nms_per_rad: f64,
    /// Coulomb level, N·m. Default 0.1.
    pub coulomb_nm: f64,
}

impl Default for FrictionParams {
    fn default() -> Self {
        Self { viscous_nms_per_rad: 0.2, coulomb_nm: 0.1 }
    }
}

/// The spring's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SpringParams {
    /// Set point, rad. Default π/2.
    pub set_point_rad: f64,
    /// Stiffness, N·m/rad. Default 5.
    pub stiffness_nm_per_rad: f64,
    /// Damping, N·m·s/rad. Default 0.05.
    pub damping_nms_per_rad: f64,
}

impl Default for SpringParams {
    fn default() -> Self {
        Self {
            set_point_rad: core::f64::consts::FRAC_PI_2,
            stiffness_nm_per_rad: 5.0,
            damping_nms_per_rad: 0.05,
        }
    }
}

impl VeParams {
    /// The environment's name, as `--ve` takes it.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Wall => NAMES[0],
            Self::Detents(_) => NAMES[1],
            Self::Block(_) => NAMES[2],
            Self::Friction(_) => NAMES[3],
            Self::Spring(_) => NAMES[4],
            Self::RapierBoxes(_) => NAMES[5],
        }
    }

    /// The environment `name` with its default parameters.
    ///
    /// # Errors
    /// A one-line message listing the names, for an unknown one.
    pub fn named(name: &str) -> Result<Self, String> {
        Ok(match name {
            "wall" => Self::Wall,
            "detents" => Self::Detents(DetentParams::default()),
            "block" => Self::Block(BlockVeParams::default()),
            "friction" => Self::Friction(FrictionParams::default()),
            "spring" => Self::Spring(SpringParams::default()),
            "rapier-boxes" => Self::RapierBoxes(BoxesParams::default()),
            other if other.parse::<crate::space::scenario::SpaceVe>().is_ok() => {
                return Err(format!(
                    "--ve {other} is an environment of the multi-axis devices (add --device pantograph or --device cartesian)"
                ))
            }
            other => return Err(format!("unknown environment '{other}' (one of: {})", NAMES.join(", "))),
        })
    }

    /// Validates the parameters and builds the environment; `wall` is the `[wall]` table.
    ///
    /// # Errors
    /// [`OutOfRange`] naming the first invalid parameter.
    pub fn build(&self, wall: &WallParams) -> Result<Environment, OutOfRange> {
        let paper_wall =
            || VirtualWall::new(wall.surface_rad, wall.stiffness_nm_per_rad, wall.damping_nms_per_rad);
        Ok(match self {
            Self::Wall => Library::Wall(paper_wall()?),
            Self::Detents(d) => {
                Library::Detents(Detents::new(d.count, d.torque_nm, d.phase_rad, d.damping_nms_per_rad)?)
            }
            Self::Block(b) => {
                paper_wall()?;
                Library::Block(Block::new(BlockParams {
                    rest_rad: wall.surface_rad,
                    mass_kg_m2: b.mass_kg_m2,
                    ground_stiffness_nm_per_rad: b.spring_nm_per_rad,
                    viscous_nms_per_rad: b.viscous_nms_per_rad,
                    coulomb_nm: b.coulomb_nm,
                    contact_stiffness_nm_per_rad: wall.stiffness_nm_per_rad,
                    contact_damping_nms_per_rad: wall.damping_nms_per_rad,
                })?)
            }
            Self::Friction(f) => Library::Friction(FrictionField::new(f.viscous_nms_per_rad, f.coulomb_nm)?),
            Self::Spring(s) => {
                Library::Spring(Spring::new(s.set_point_rad, s.stiffness_nm_per_rad, s.damping_nms_per_rad)?)
            }
            Self::RapierBoxes(p) => Library::Other(Boxes::new(*p)?),
        })
    }
}

/// The environment's fixed marks (detents, a set point), rad.
#[must_use]
pub fn marks(environment: &Environment) -> Vec<f64> {
    let mut marks = Vec::new();
    haptic_ve::Environment::marks(environment, &mut |m| marks.push(m));
    marks
}
