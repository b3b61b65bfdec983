//! The two choices every scattering analysis takes, shared by the paper's model (the
//! `scattering` module) and the maps as implemented (the `implemented` module): which
//! variables the rate transitions act on, and which path computes `λ_max(S*S)`. Public
//! through `scattering`, which re-exports them. The variables without their parameters,
//! [`Block`], are also the block an energy audit runs (`energy_audit` re-exports it).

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

impl Variables {
    /// The variables without their parameters.
    #[must_use]
    pub fn block(self) -> Block {
        match self {
            Self::Power => Block::Power,
            Self::Wave { .. } => Block::Wave,
        }
    }
}

/// Which variables the rate transitions act on, without their parameters: the block an
/// energy audit runs, and what names a scattering analysis ([`Variables::block`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Block {
    /// Wave variables: downsample `u`, hold `v`.
    Wave,
    /// Power variables: downsample the velocity, hold the force.
    Power,
}

haptic_hal::names!(Block { Power => "power", Wave => "wave" });

/// How `λ_max(S*S)` is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// `n` closed-form 2×2 blocks (25)/(26): O(n) per frequency.
    Block,
    /// The dense (2n)×(2n) matrices: O(n³) per frequency, for cross-checking.
    Dense,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_block_parses_from_its_name_and_displays_it() {
        for block in Block::ALL {
            assert_eq!(block.to_string(), block.name());
            assert_eq!(block.name().parse::<Block>(), Ok(block));
        }
        assert_eq!(Block::ALL.map(Block::name), ["power", "wave"]);
        for wrong in ["", "powerr", "Wave", "conventional"] {
            let error = wrong.parse::<Block>().unwrap_err();
            assert_eq!(error.to_string(), "expected one of: power, wave", "{wrong:?}");
        }
    }

    #[test]
    fn variables_name_their_block() {
        assert_eq!(Variables::Power.block(), Block::Power);
        assert_eq!(Variables::Wave { b: 1.5 }.block(), Block::Wave);
    }
}
