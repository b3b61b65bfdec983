//! Any environment of the library behind one statically dispatched type.

use super::{
    Block, ContactModel, Detents, Environment, EnvironmentState, FrictionField, Integration, PlanarBodies,
    Spring, Step, Tuning, VirtualWall,
};
use haptic_hal::range::OutOfRange;

/// One of the library's environments, or an environment `X` of the user's, chosen at run
/// time and dispatched by `match` (no trait objects): what the command line's `--ve NAME`
/// builds. Without an `X` of one's own, [`Never`] leaves only the library.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Library<X = Never> {
    /// The paper's wall.
    Wall(VirtualWall),
    /// Detents.
    Detents(Detents),
    /// A movable block.
    Block(Block),
    /// A friction field.
    Friction(FrictionField),
    /// A spring to a set point.
    Spring(Spring),
    /// An environment from outside the library.
    Other(X),
}

/// No environment: the [`Library`] without one from outside.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Never {}

impl Environment for Never {
    fn force(&self, _: f64, _: f64, _: Step) -> f64 {
        match *self {}
    }
    fn stored_energy(&self, _: f64) -> f64 {
        match *self {}
    }
}

impl<X> Default for Library<X> {
    fn default() -> Self {
        Self::Wall(VirtualWall::paper())
    }
}

macro_rules! each {
    ($self:expr, $env:ident => $body:expr) => {
        match $self {
            Library::Wall($env) => $body,
            Library::Detents($env) => $body,
            Library::Block($env) => $body,
            Library::Friction($env) => $body,
            Library::Spring($env) => $body,
            Library::Other($env) => $body,
        }
    };
}

impl<X: Environment> Environment for Library<X> {
    fn name(&self) -> &'static str {
        each!(self, e => e.name())
    }
    fn force(&self, position_rad: f64, velocity_rad_s: f64, step: Step) -> f64 {
        each!(self, e => e.force(position_rad, velocity_rad_s, step))
    }
    fn stored_energy(&self, position_rad: f64) -> f64 {
        each!(self, e => e.stored_energy(position_rad))
    }
    fn advance(&mut self, position_rad: f64, velocity_rad_s: f64, force_nm: f64, step: Step) {
        each!(self, e => e.advance(position_rad, velocity_rad_s, force_nm, step));
    }
    fn wave_response(&self, position_rad: f64, w: f64, b: f64, step: Step) -> (f64, f64) {
        each!(self, e => e.wave_response(position_rad, w, b, step))
    }
    fn power_step(&mut self, position_rad: f64, velocity_rad_s: f64, step: Step) -> f64 {
        each!(self, e => e.power_step(position_rad, velocity_rad_s, step))
    }
    fn wave_step(&mut self, position_rad: f64, w: f64, b: f64, step: Step) -> (f64, f64) {
        each!(self, e => e.wave_step(position_rad, w, b, step))
    }
    fn drift_correction(&self, integration: Integration) -> Result<(), &'static str> {
        each!(self, e => e.drift_correction(integration))
    }
    fn penetration(&self, position_rad: f64) -> f64 {
        each!(self, e => e.penetration(position_rad))
    }
    fn surface_stiffness(&self) -> Option<f64> {
        each!(self, e => e.surface_stiffness())
    }
    fn contact_model(&self) -> Option<ContactModel> {
        each!(self, e => e.contact_model())
    }
    fn state(&self) -> EnvironmentState {
        each!(self, e => e.state())
    }
    fn bodies(&self, bodies: &mut PlanarBodies) {
        each!(self, e => e.bodies(bodies));
    }
    fn marks(&self, mark: &mut dyn FnMut(f64)) {
        each!(self, e => e.marks(mark));
    }
    fn reset(&mut self, position_rad: f64) {
        each!(self, e => e.reset(position_rad));
    }
    fn parameter_names(&self) -> &'static [&'static str] {
        each!(self, e => e.parameter_names())
    }
    fn parameter(&self, name: &str) -> Option<f64> {
        each!(self, e => e.parameter(name))
    }
    fn tune(&mut self, name: &str, value: f64, position_rad: f64) -> Result<Tuning, OutOfRange> {
        each!(self, e => e.tune(name, value, position_rad))
    }
}

macro_rules! from {
    ($($variant:ident($ty:ty)),*) => {$(
        impl<X> From<$ty> for Library<X> {
            fn from(environment: $ty) -> Self {
                Self::$variant(environment)
            }
        }
    )*};
}
from!(Wall(VirtualWall), Detents(Detents), Block(Block), Friction(FrictionField), Spring(Spring));
