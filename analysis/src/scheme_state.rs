//! What a scheme's own state did over a run: the account that makes it passive (the
//! observer of `tdpa`, the consumable energy of `eba`, the reservoir of `pspm`, the filter
//! bank's local model, the model-mediated scheme's reservoir) at its lowest, and how often and how hard the scheme acted. Gathered
//! from each step's [`SchemeState`] by the run's summary, live or from a recording.

use haptic_driver::scheme::SchemeState;

/// A scheme's own figures over a run (JSON: an object tagged by `scheme`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "scheme", rename_all = "kebab-case")]
pub enum SchemeFigures {
    /// The time-domain passivity approach.
    Tdpa {
        /// The passivity observer's lowest value after a step, J (negative only while a deficit
        /// waits for motion: at zero velocity no damper acts).
        observer_min_j: f64,
        /// The fraction of steps the passivity controller damped.
        controller_acting_fraction: f64,
        /// Its largest damping, N·m·s/rad.
        controller_damping_max_nms_per_rad: f64,
    },
    /// The energy-bounding algorithm.
    Eba {
        /// The consumable energy's lowest value, J.
        consumable_min_j: f64,
        /// The second bound's lowest prediction, J (never negative).
        predicted_min_j: f64,
    },
    /// Passive set-position modulation.
    Pspm {
        /// The reservoir's lowest value, J.
        reservoir_min_j: f64,
        /// Its highest, J.
        reservoir_max_j: f64,
        /// The coupling spring's largest deflection `|θ − set|`, rad.
        coupling_deflection_max_rad: f64,
    },
    /// The wave filter bank.
    WaveFilterBank {
        /// The most the local model's spring stored, J.
        local_stored_max_j: f64,
        /// The fraction of steps the local model was engaged.
        local_engaged_fraction: f64,
    },
    /// The model-mediated scheme (over the steps after its first model).
    ModelMediated {
        /// The reservoir's lowest value, J (below zero when the rendering handed out more
        /// than the rendered spring held).
        reservoir_min_j: f64,
        /// Its highest, J.
        reservoir_max_j: f64,
        /// The farthest the rendered surface was short of the model's, rad.
        shortfall_max_rad: f64,
        /// The fraction of steps it was short (the surface being moved in).
        short_fraction: f64,
    },
}

/// Running extremes and counts of a run's [`SchemeState`]s, in constant memory.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SchemeAccount {
    kind: Option<SchemeState>,
    steps: u64,
    acting: u64,
    /// The account's lowest and highest, the second figure's lowest and highest.
    a: (f64, f64),
    b: (f64, f64),
}

impl SchemeAccount {
    /// One step's state (`None`: a scheme without one), with the angle it was measured at.
    #[inline]
    pub(crate) fn observe(&mut self, state: Option<SchemeState>, angle_rad: f64) {
        let Some(state) = state else { return };
        let (a, b, acting) = match state {
            SchemeState::Tdpa { observer_j, damping_nms_per_rad } => {
                (observer_j, damping_nms_per_rad, damping_nms_per_rad > 0.0)
            }
            SchemeState::Eba { consumable_j, predicted_j } => (consumable_j, predicted_j, false),
            SchemeState::Pspm { reservoir_j, set_position_rad } => {
                (reservoir_j, (angle_rad - set_position_rad).abs(), false)
            }
            SchemeState::FilterBank { local_stored_j, engaged } => (local_stored_j, 0.0, engaged),
            SchemeState::ModelMediated { reservoir_j, shortfall_rad } => {
                (reservoir_j, shortfall_rad, shortfall_rad > 0.0)
            }
        };
        if self.kind.is_none() {
            (self.kind, self.a, self.b) = (Some(state), (a, a), (b, b));
        }
        self.steps += 1;
        self.acting += u64::from(acting);
        self.a = (self.a.0.min(a), self.a.1.max(a));
        self.b = (self.b.0.min(b), self.b.1.max(b));
    }

    /// The figures, if any step had a state.
    pub(crate) fn figures(&self) -> Option<SchemeFigures> {
        let fraction = self.acting as f64 / self.steps.max(1) as f64;
        Some(match self.kind? {
            SchemeState::Tdpa { .. } => SchemeFigures::Tdpa {
                observer_min_j: self.a.0,
                controller_acting_fraction: fraction,
                controller_damping_max_nms_per_rad: self.b.1,
            },
            SchemeState::Eba { .. } => {
                SchemeFigures::Eba { consumable_min_j: self.a.0, predicted_min_j: self.b.0 }
            }
            SchemeState::Pspm { .. } => SchemeFigures::Pspm {
                reservoir_min_j: self.a.0,
                reservoir_max_j: self.a.1,
                coupling_deflection_max_rad: self.b.1,
            },
            SchemeState::FilterBank { .. } => SchemeFigures::WaveFilterBank {
                local_stored_max_j: self.a.1,
                local_engaged_fraction: fraction,
            },
            SchemeState::ModelMediated { .. } => SchemeFigures::ModelMediated {
                reservoir_min_j: self.a.0,
                reservoir_max_j: self.a.1,
                shortfall_max_rad: self.b.1,
                short_fraction: fraction,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_extremes_and_fractions_are_those_of_the_steps() {
        let mut account = SchemeAccount::default();
        assert_eq!(account.figures(), None, "no state, no figures");
        account.observe(None, 0.0);
        assert_eq!(account.figures(), None);
        for (k, (observer_j, damping)) in
            [(0.5, 0.0), (-0.25, 3.0), (1.0, 0.0), (0.0, 1.5)].into_iter().enumerate()
        {
            account.observe(Some(SchemeState::Tdpa { observer_j, damping_nms_per_rad: damping }), k as f64);
        }
        assert_eq!(
            account.figures(),
            Some(SchemeFigures::Tdpa {
                observer_min_j: -0.25,
                controller_acting_fraction: 0.5,
                controller_damping_max_nms_per_rad: 3.0,
            })
        );
        let mut pspm = SchemeAccount::default();
        for (angle, set) in [(1.0, 1.0), (1.5, 1.2), (0.9, 1.0)] {
            pspm.observe(Some(SchemeState::Pspm { reservoir_j: angle - 1.0, set_position_rad: set }), angle);
        }
        let Some(SchemeFigures::Pspm { reservoir_min_j, reservoir_max_j, coupling_deflection_max_rad }) =
            pspm.figures()
        else {
            panic!("pspm's figures")
        };
        assert!((reservoir_min_j + 0.1).abs() < 1e-12 && (reservoir_max_j - 0.5).abs() < 1e-12);
        assert!((coupling_deflection_max_rad - 0.3).abs() < 1e-12);
        let mut bank = SchemeAccount::default();
        for (stored, engaged) in [(0.0, false), (0.2, true), (0.1, true)] {
            bank.observe(Some(SchemeState::FilterBank { local_stored_j: stored, engaged }), 0.0);
        }
        assert_eq!(
            bank.figures(),
            Some(SchemeFigures::WaveFilterBank {
                local_stored_max_j: 0.2,
                local_engaged_fraction: 2.0 / 3.0
            })
        );
        let json = serde_json::to_value(bank.figures()).unwrap();
        assert_eq!(json["scheme"], "wave-filter-bank");
    }
}
