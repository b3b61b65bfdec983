//! The two choices every scattering analysis takes, shared by the paper's model (the
//! `scattering` module) and the maps as implemented (the `implemented` module): which
//! variables the rate transitions act on, and which path computes `λ_max(S*S)`. Public
//! through `scattering`, which re-exports them.

/// Which variables the rate transitions act on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Variables {
    /// Velocity and force (the conventional scheme, eq. 5).
    Power,
    /// Wave variables with impedance `b` (the multirate wave transform, eq. 23).
    Wave {
        /// Wave impedance, N·m·s/rad (> 0).
        b: f64,
    },
}

/// How `λ_max(S*S)` is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// `n` closed-form 2×2 blocks (25)/(26): O(n) per frequency.
    Block,
    /// The dense (2n)×(2n) matrices: O(n³) per frequency, for cross-checking.
    Dense,
}
