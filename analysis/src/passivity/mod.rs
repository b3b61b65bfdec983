//! Passivity analysis of the rate transitions: frequency-domain scattering norms (paper
//! Sec. II and IV, Fig. 2, Appendix), in the paper's model and as implemented, time-domain
//! energy audits, and the impedance a scheme renders at the handle.

mod choices;
pub mod energy_audit;
pub mod impedance;
pub mod implemented;
pub mod scattering;
