//! The environment's parameters as Foxglove parameters, and what the live view knows of each:
//! the value in effect (what the VE renders), and a request that is not in effect yet.

use foxglove::websocket::{Parameter, ParameterValue};
use haptic_driver::tuning::TuningSource;
use std::collections::BTreeMap;
use std::sync::{Mutex, MutexGuard, PoisonError};

/// What a parameter's requested value is called: its name with this suffix.
pub const REQUESTED_SUFFIX: &str = ".requested";

/// One parameter: the value in effect, and what is asked of it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry {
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
            .map(|(name, in_effect)| (name, Entry { in_effect, requested: None, waiting: None }))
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

    /// Takes a set from a client: a known parameter (or its `.requested` name) with a finite,
    /// non-negative number. Returns the parameter's name if the request was queued.
    pub(crate) fn request(&self, parameter: &Parameter) -> Option<String> {
        let value = match parameter.value {
            Some(ParameterValue::Float64(x)) => x,
            Some(ParameterValue::Integer(i)) => i as f64,
            _ => return None,
        };
        if !(value.is_finite() && value >= 0.0) {
            return None;
        }
        let name = parameter.name.strip_suffix(REQUESTED_SUFFIX).unwrap_or(&parameter.name);
        let mut entries = lock(&self.entries);
        let entry = entries.get_mut(name)?;
        entry.requested = Some(value);
        lock(&self.queue).push((name.to_owned(), value));
        Some(name.to_owned())
    }

    /// Takes what the VE said on `/events` about a parameter; returns its name if the text was
    /// about one of them.
    pub(crate) fn observe(&self, event: &str) -> Option<String> {
        let (name, value, applied) = tuning_event(event)?;
        let mut entries = lock(&self.entries);
        let entry = entries.get_mut(name)?;
        if entry.requested == Some(value) {
            entry.requested = None;
        }
        if applied {
            entry.in_effect = value;
            if entry.waiting == Some(value) {
                entry.waiting = None;
            }
        } else {
            entry.waiting = Some(value);
        }
        Some(name.to_owned())
    }
}

/// A tuning event's parameter, value and whether it was applied (`false`: it waits), from the
/// texts of [`haptic_logger::events::describe`].
fn tuning_event(text: &str) -> Option<(&str, f64, bool)> {
    let (body, applied) = if let Some(rest) = text.strip_prefix("tuned: ") {
        (rest.strip_suffix(" from this VE update")?, true)
    } else {
        let rest = text.strip_prefix("tuning requested: ")?;
        (rest.split_once(" waits")?.0, false)
    };
    let (name, value) = body.split_once(" = ")?;
    Some((name, value.parse().ok()?, applied))
}

impl TuningSource for LiveParameters {
    /// Never waits: if a client is setting a parameter right now, its request is taken at the
    /// next update.
    fn poll(&self, request: &mut dyn FnMut(&str, f64)) {
        if let Ok(mut queue) = self.queue.try_lock() {
            for (name, value) in queue.drain(..) {
                request(&name, value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_driver::scheme::Tuned;
    use haptic_driver::telemetry::RunEvent;
    use haptic_logger::events::describe;

    const K: &str = "stiffness_nm_per_rad";

    fn said(value: f64, applied: bool) -> String {
        describe(&RunEvent::Tuned(Tuned { name: K, value, applied })).1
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
            assert_eq!(tuning_event(&said(v, true)), Some((K, v, true)));
            assert_eq!(tuning_event(&said(v, false)), Some((K, v, false)));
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
        p.poll(&mut |name, v| polled.push((name.to_owned(), v)));
        assert_eq!(polled, [(K.to_owned(), 300.0)]);
        // the VE says it waits; a softer request then goes through at once and the stiffer
        // one still waits (as the VE keeps it)
        p.observe(&said(300.0, false));
        assert_eq!((p.in_effect(K), p.pending(K)), (Some(100.0), Some(300.0)));
        set(K, 50.0);
        assert_eq!(p.pending(K), Some(50.0));
        p.observe(&said(50.0, true));
        assert_eq!((p.in_effect(K), p.pending(K)), (Some(50.0), Some(300.0)));
        p.observe(&said(300.0, true));
        assert_eq!((p.in_effect(K), p.pending(K)), (Some(300.0), None));
        assert_eq!(value(&p.both(K), "stiffness_nm_per_rad.requested"), Some(300.0));
    }

    #[test]
    fn bad_requests_are_refused() {
        let p = wall();
        for bad in [
            Parameter::float64(K, -1.0),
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
}
