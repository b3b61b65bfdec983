//! Judging runs and schemes: what a run reports, whether it was stable, and how passive a
//! scheme's rate transitions are.
//!
//! * [`summary`]: the figures users judge a run by ([`summary::SummarySink`] gathers them in
//!   constant memory while the run goes on, or from a recording read back);
//! * [`classify`]: what "stable" means, in one place;
//! * [`fidelity`]: how far a run is from its single-rate reference, and the passivity tolerance;
//! * [`scheme_state`]: what a scheme's own state (an observer, a reservoir, a bound) did;
//! * [`spectrum`]: the dominant frequency of a signal (where the force ripple sits);
//! * [`passivity`]: the rate transitions' scattering norms in the frequency domain, in the
//!   paper's model and as implemented, time-domain energy audits, and the impedance a scheme
//!   renders at the handle.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod classify;
pub mod fidelity;
pub mod passivity;
pub mod scheme_state;
pub mod spectrum;
pub mod summary;
