//! The environment's parameters as Foxglove parameters, and what the live view knows of each:
//! the value in effect (what the VE renders), and a request that is not in effect yet.
//!
//! The rules of what a client may set are the VE's ([`haptic_driver::tuning`]: every request
//! applied, waiting or refused with its reason, a stiffness at least a tenth of the run's
//! starting one); the live view checks them too ([`admissible`]) so that its answer to a
//! `setParameters` and its `getParameters` never show as requested a value the VE will refuse.
//! Such a request still goes to the VE, which refuses it with an event on `/events` (and in
//! the recording) naming why.

use foxglove::websocket::{Parameter, ParameterValue};
use haptic_driver::tuning::{admissible, TuningSource};
use std::collections::BTreeMap;
use std::sync::{Mutex, MutexGuard, PoisonError};

/// What a parameter's requested value is called: its name with this suffix.
pub const REQUESTED_SUFFIX: &str = ".requested";

/// One parameter: the value in effect, and what is asked of it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry {
    /// The value the run started with (the live limits are relative to it).
    started: f64,
    /// The value the VE renders (the initial one, or the last change it reported).
    in_effect: f64,
    /// Asked for by a client, and not yet taken up by the VE (no event says what became of it).
    requested: Option<f64>,
    /// Taken up by the VE, which said it waits (a stiffer wall in contact).
    waiting: Option<f64>,
}

impl Entry {
    /// The value asked for and not in effect, or the value in effect if nothing is pending.
    fn requested(&self) -> f64 {
        self.requested.or(self.waiting).unwrap_or(self.in_effect)
    }
}

/// The environment's parameters as Foxglove parameters: a client gets and sets them; a set
/// one is queued for the VE, which applies it at an update (see [`haptic_driver::tuning`]).
///
/// Each parameter `p` is served twice: `p` is the value in effect (what the environment
/// renders now), `p.requested` the value a client asked for that is not in effect yet (the
/// VE has not reached its next update, or the change waits until it adds no energy), or `p`'s
/// own value when nothing is pending. Setting either asks for `p`. The live view learns what
/// the VE did from the run's `/events` (`tuned: …`, `tuning requested: … waits …`), the same
/// events a recording keeps.
#[derive(Debug, Default)]
pub struct LiveParameters {
    entries: Mutex<BTreeMap<String, Entry>>,
    /// Requests not yet polled by the VE.
    queue: Mutex<Vec<(String, f64)>>,
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(PoisonError::into_inner)
}

impl LiveParameters {
    /// The parameters `values` (name and value at the start).
    #[must_use]
    pub fn new(values: impl IntoIterator<Item = (String, f64)>) -> Self {
        let entries = values
            .into_iter()
            .map(|(name, in_effect)| {
                (name, Entry { started: in_effect, in_effect, requested: None, waiting: None })
            })
            .collect();
        Self { entries: Mutex::new(entries), queue: Mutex::default() }
    }

    /// The value of `name` in effect now, if it is a parameter.
    #[must_use]
    pub fn in_effect(&self, name: &str) -> Option<f64> {
        lock(&self.entries).get(name).map(|e| e.in_effect)
    }

    /// The value asked for `name` and not in effect yet, if there is one.
    #[must_use]
    pub fn pending(&self, name: &str) -> Option<f64> {
        lock(&self.entries).get(name).and_then(|e| e.requested.or(e.waiting))
    }

    /// The Foxglove parameters called `names` (all of them if `names` is empty): each
    /// parameter's value in effect, and its requested value.
    pub(crate) fn parameters(&self, names: &[String]) -> Vec<Parameter> {
        let entries = lock(&self.entries);
        let mut out = Vec::new();
        for (name, entry) in entries.iter() {
            let requested = format!("{name}{REQUESTED_SUFFIX}");
            if names.is_empty() || names.contains(name) {
                out.push(Parameter::float64(name.clone(), entry.in_effect));
            }
            if names.is_empty() || names.contains(&requested) {
                out.push(Parameter::float64(requested, entry.requested()));
            }
        }
        out
    }

    /// Both Foxglove parameters of `name` (in effect and requested).
    pub(crate) fn both(&self, name: &str) -> Vec<Parameter> {
        self.parameters(&[name.to_owned(), format!("{name}{REQUESTED_SUFFIX}")])
    }

    /// Takes a set from a client: a known parameter (or its `.requested` name) with a number.
    /// Returns the parameter's name if the request went to the VE: then it is the requested
    /// value until the VE says what became of it, unless it is outside the live limits (see
    /// [`admissible`]): the VE will refuse it, so nothing is shown as requested.
    pub(crate) fn request(&self, parameter: &Parameter) -> Option<String> {
        let value = match parameter.value {
            Some(ParameterValue::Float64(x)) => x,
            Some(ParameterValue::Integer(i)) => i as f64,
            _ => return None,
        };
        if !value.is_finite() {
            return None;
        }
        let name = parameter.name.strip_suffix(REQUESTED_SUFFIX).unwrap_or(&parameter.name);
        let mut entries = lock(&self.entries);
        let entry = entries.get_mut(name)?;
        if admissible(name, value, Some(entry.started)).is_ok() {
            entry.requested = Some(value);
        }
        lock(&self.queue).push((name.to_owned(), value));
        Some(name.to_owned())
    }

    /// Takes what the VE said on `/events` about a parameter; returns its name if the text was
    /// about one of them.
    pub(crate) fn observe(&self, event: &str) -> Option<String> {
        let (name, value, said) = tuning_event(event)?;
        let mut entries = lock(&self.entries);
        let entry = entries.get_mut(name)?;
        if entry.requested == Some(value) {
            entry.requested = None;
        }
        match said {
            Said::Applied => {
                entry.in_effect = value;
                if entry.waiting == Some(value) {
                    entry.waiting = None;
                }
            }
            Said::Waits => entry.waiting = Some(value),
            Said::Refused => {
                if entry.waiting == Some(value) {
                    entry.waiting = None;
                }
            }
        }
        Some(name.to_owned())
    }
}

/// What a tuning event said of a request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Said {
    /// In effect.
    Applied,
    /// Waiting (a stiffer wall in contact).
    Waits,
    /// Refused: never in effect.
    Refused,
}

/// A tuning event's parameter, value and what became of it, from the texts of
/// [`haptic_logger::events::describe`].
fn tuning_event(text: &str) -> Option<(&str, f64, Said)> {
    let (body, said) = if let Some(rest) = text.strip_prefix("tuned: ") {
        (rest.strip_suffix(" from this VE update")?, Said::Applied)
    } else if let Some(rest) = text.strip_prefix("tuning refused: ") {
        (rest.split_once(": ")?.0, Said::Refused)
    } else {
        let rest = text.strip_prefix("tuning requested: ")?;
        (rest.split_once(" waits")?.0, Said::Waits)
    };
    let (name, value) = body.split_once(" = ")?;
    Some((name, value.parse().ok()?, said))
}

impl TuningSource for LiveParameters {
    /// Never waits: if a client is setting a parameter right now, its request is taken at the
    /// next update. The requests the VE does not take now stay queued, in order.
    fn poll(&self, take: &mut dyn FnMut(&str, f64) -> bool) {
        if let Ok(mut queue) = self.queue.try_lock() {
            let taken = queue.iter().take_while(|(name, value)| take(name, *value)).count();
            queue.drain(..taken);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_driver::scheme::Tuned;
    use haptic_driver::telemetry::RunEvent;
    use haptic_driver::tuning::{TuningOutcome, TuningRefusal};
    use haptic_logger::events::describe;

    const K: &str = "stiffness_nm_per_rad";

    fn said(value: f64, applied: bool) -> String {
        let outcome = if applied { TuningOutcome::Applied } else { TuningOutcome::Waiting };
        describe(&RunEvent::Tuned(Tuned { name: K, value, outcome })).1
    }

    fn refused(value: f64, why: TuningRefusal) -> String {
        describe(&RunEvent::Tuned(Tuned { name: K, value, outcome: TuningOutcome::Refused(why) })).1
    }

    fn value(parameters: &[Parameter], name: &str) -> Option<f64> {
        parameters.iter().find(|p| p.name == name).and_then(|p| match p.value {
            Some(ParameterValue::Float64(x)) => Some(x),
            _ => None,
        })
    }

    fn wall() -> LiveParameters {
        LiveParameters::new([(K.to_owned(), 100.0), ("damping_nms_per_rad".to_owned(), 0.0)])
    }

    #[test]
    fn the_events_texts_are_read_back_exactly() {
        for v in [50.0, 300.0, 0.1 + 0.2, 1e-9] {
            assert_eq!(tuning_event(&said(v, true)), Some((K, v, Said::Applied)));
            assert_eq!(tuning_event(&said(v, false)), Some((K, v, Said::Waits)));
            let why = TuningRefusal::BelowMinimum { minimum: 10.0 };
            assert_eq!(tuning_event(&refused(v, why)), Some((K, v, Said::Refused)));
        }
        assert_eq!(tuning_event("contact begin"), None);
        assert_eq!(tuning_event("tuned: k = x from this VE update"), None);
    }

    #[test]
    fn a_request_is_pending_until_the_ve_says_it_is_in_effect() {
        let p = wall();
        let set = |name: &str, v: f64| p.request(&Parameter::float64(name, v));
        assert_eq!(set(K, 300.0).as_deref(), Some(K));
        let all = p.parameters(&[]);
        assert_eq!(value(&all, K), Some(100.0), "in effect: the old wall");
        assert_eq!(value(&all, "stiffness_nm_per_rad.requested"), Some(300.0));
        assert_eq!(value(&all, "damping_nms_per_rad.requested"), Some(0.0), "nothing pending");
        let mut polled = Vec::new();
        p.poll(&mut |name, v| {
            polled.push((name.to_owned(), v));
            true
        });
        assert_eq!(polled, [(K.to_owned(), 300.0)]);
        // the VE says it waits; a softer request then cancels it (the VE says so) and goes
        // through at once
        p.observe(&said(300.0, false));
        assert_eq!((p.in_effect(K), p.pending(K)), (Some(100.0), Some(300.0)));
        set(K, 50.0);
        assert_eq!(p.pending(K), Some(50.0));
        p.observe(&refused(300.0, TuningRefusal::Superseded { by: 50.0 }));
        p.observe(&said(50.0, true));
        assert_eq!((p.in_effect(K), p.pending(K)), (Some(50.0), None));
        set(K, 300.0);
        p.observe(&said(300.0, true));
        assert_eq!((p.in_effect(K), p.pending(K)), (Some(300.0), None));
        assert_eq!(value(&p.both(K), "stiffness_nm_per_rad.requested"), Some(300.0));
    }

    #[test]
    fn bad_requests_are_refused() {
        let p = wall();
        for bad in [
            Parameter::float64(K, f64::NAN),
            Parameter::float64(K, f64::INFINITY),
            Parameter::float64("unknown", 1.0),
            Parameter::string(K, "stiff"),
            Parameter { name: K.into(), r#type: None, value: None },
        ] {
            assert_eq!(p.request(&bad), None, "{bad:?}");
        }
        assert_eq!(p.pending(K), None);
        // the requested name asks for the parameter; an integer is a number
        let integer = Parameter {
            name: "stiffness_nm_per_rad.requested".into(),
            r#type: None,
            value: Some(ParameterValue::Integer(70)),
        };
        assert_eq!(p.request(&integer).as_deref(), Some(K));
        assert_eq!(p.pending(K), Some(70.0));
        assert_eq!(p.observe("tuned: unknown = 1 from this VE update"), None);
    }

    #[test]
    fn a_request_outside_the_live_limits_goes_to_the_ve_but_is_never_shown_as_requested() {
        let p = wall();
        for value in [5.0, -1.0] {
            assert_eq!(p.request(&Parameter::float64(K, value)).as_deref(), Some(K), "the VE says why");
            assert_eq!(p.pending(K), None, "{value} is not pending: it will be refused");
        }
        p.observe(&refused(5.0, TuningRefusal::BelowMinimum { minimum: 10.0 }));
        assert_eq!((p.in_effect(K), p.pending(K)), (Some(100.0), None));
        // a waiting request the VE says was superseded is no longer pending
        p.request(&Parameter::float64(K, 300.0));
        p.observe(&said(300.0, false));
        p.request(&Parameter::float64(K, 50.0));
        p.observe(&refused(300.0, TuningRefusal::Superseded { by: 50.0 }));
        assert_eq!(p.pending(K), Some(50.0));
        p.observe(&said(50.0, true));
        assert_eq!((p.in_effect(K), p.pending(K)), (Some(50.0), None));
    }

    #[test]
    fn requests_the_ve_does_not_take_stay_queued_in_order() {
        let p = wall();
        for v in [50.0, 40.0, 30.0] {
            p.request(&Parameter::float64(K, v));
        }
        let mut taken = Vec::new();
        p.poll(&mut |_, v| {
            if taken.len() == 2 {
                return false;
            }
            taken.push(v);
            true
        });
        p.poll(&mut |_, v| {
            taken.push(v);
            true
        });
        assert_eq!(taken, [50.0, 40.0, 30.0]);
    }
}
