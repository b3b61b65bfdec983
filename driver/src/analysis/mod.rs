//! Passivity analysis of the rate transitions: frequency-domain scattering norms (paper
//! Sec. II and IV, Fig. 2, Appendix) and time-domain energy audits.

pub mod energy_audit;
pub mod implemented;
pub mod scattering;
