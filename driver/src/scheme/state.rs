//! What a scheme's haptic half holds of its own beside the waves, after each step: the
//! accounts that make it passive and what it acts with. The runner puts it in every
//! [`TickSample`](crate::telemetry::TickSample); a recording writes it on `/energy`, and
//! `haptic inspect` judges it.

/// A scheme's own state after a control step (the wave, conventional and single-rate schemes
/// have none beyond the waves and the ledger).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum SchemeState {
    /// Index 0: the time-domain passivity approach ([`super::tdpa`]).
    Tdpa {
        /// The passivity observer after the controller, J: the port's measured energy plus
        /// the coming period's work ([`TdpaHaptic::observed_j`](super::tdpa::TdpaHaptic::observed_j)).
        observer_j: f64,
        /// The passivity controller's damping in the step, N·m·s/rad (0: not acting).
        damping_nms_per_rad: f64,
    },
    /// Index 1: the energy-bounding algorithm ([`super::eba`]).
    Eba {
        /// The consumable energy the first bound spends, J
        /// ([`EbaHaptic::consumable_j`](super::eba::EbaHaptic::consumable_j)).
        consumable_j: f64,
        /// The second bound's prediction, J, never negative
        /// ([`EbaHaptic::predicted_j`](super::eba::EbaHaptic::predicted_j)).
        predicted_j: f64,
    },
    /// Index 2: passive set-position modulation ([`super::pspm`]).
    Pspm {
        /// The energy reservoir, J ([`PspmHaptic::reservoir_j`](super::pspm::PspmHaptic::reservoir_j)).
        reservoir_j: f64,
        /// The set position the coupling spring pulls towards, rad.
        set_position_rad: f64,
    },
    /// Index 3: the wave filter bank ([`super::filter_bank`]).
    FilterBank {
        /// The energy the local model's spring stores, J.
        local_stored_j: f64,
        /// Whether the local model was engaged (the VE's last answer rendered a force).
        engaged: bool,
    },
    /// Index 4: the model-mediated scheme ([`super::model_mediated`]).
    ModelMediated {
        /// The energy reservoir that pays for moving the rendered surface, J
        /// ([`ModelMediatedHaptic::reservoir_j`](super::model_mediated::ModelMediatedHaptic::reservoir_j)).
        reservoir_j: f64,
        /// How far the rendered surface is short of the model's, rad (0: the model rendered).
        shortfall_rad: f64,
    },
}
