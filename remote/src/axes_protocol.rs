//! Between the multi-axis frames and the driver's multi-axis messages: a port's vector as
//! [`MAX_AXES`] numbers (the rest 0), `u_r` with its sequence and sums, `v_r` with its
//! account and the VE's report, the environment's bodies for the scene.

use haptic_driver::axes::{Answer, DownAxes, UpAxes, Vector};
use haptic_ve::{PlanarBodies, PlanarBody};
use haptic_wire::{AxesDown, AxesUp, AxesVector, WireBody, MAX_AXES, WIRE_BODIES};

/// `x` on the wire: its `T` components, then zeros.
#[must_use]
pub fn to_wire<const T: usize>(x: &Vector<T>) -> AxesVector {
    let mut out = [0.0; MAX_AXES];
    for (o, v) in out.iter_mut().zip(x.iter()) {
        *o = *v;
    }
    out
}

/// The first `T` components of a vector on the wire.
#[must_use]
pub fn from_wire<const T: usize>(x: &AxesVector) -> Vector<T> {
    Vector::<T>::from_fn(|i, _| x.get(i).copied().unwrap_or(0.0))
}

/// `up`, sent at `tick`, `sent_ns` on the sender's clock.
#[must_use]
pub fn up_frame<const T: usize>(up: &UpAxes<T>, tick: u64, sent_ns: u64) -> AxesUp {
    AxesUp {
        tick,
        sent_ns,
        u: to_wire(&up.u),
        seq: up.seq,
        sum: to_wire(&up.sum),
        sent_at: to_wire(&up.sent_at),
    }
}

/// The driver's message an up frame carries.
#[must_use]
pub fn up_message<const T: usize>(up: &AxesUp) -> UpAxes<T> {
    UpAxes { u: from_wire(&up.u), seq: up.seq, sum: from_wire(&up.sum), sent_at: from_wire(&up.sent_at) }
}

/// `answer` to the up frame sent at `echo_ns`, with the environment's `bodies` after it
/// (the first [`WIRE_BODIES`]).
#[must_use]
pub fn down_frame<const T: usize>(answer: &Answer<T>, echo_ns: u64, bodies: &PlanarBodies) -> AxesDown {
    let mut wire = [[0.0; 5]; WIRE_BODIES];
    let shown = bodies.as_slice().iter().take(WIRE_BODIES);
    for (w, b) in wire.iter_mut().zip(shown) {
        *w = wire_body(b);
    }
    AxesDown {
        echo_ns,
        v: to_wire(&answer.down.v),
        emitted_before: answer.down.emitted_before,
        work_j: answer.work_j,
        finite: answer.finite,
        body_count: bodies.as_slice().len().min(WIRE_BODIES) as u8,
        bodies: wire,
    }
}

/// The answer a down frame carries, finite only if the VE said so and every number of it
/// is (a VE that blew up, or a peer that says it did not, stops the run alike).
#[must_use]
pub fn answer<const T: usize>(down: &AxesDown) -> Answer<T> {
    let v = from_wire::<T>(&down.v);
    let finite = down.finite
        && v.iter().all(|x| x.is_finite())
        && down.emitted_before.is_finite()
        && down.work_j.is_finite();
    Answer { down: DownAxes { v, emitted_before: down.emitted_before }, work_j: down.work_j, finite }
}

/// The bodies a down frame carries, into `bodies`.
pub fn bodies(down: &AxesDown, bodies: &mut PlanarBodies) {
    bodies.clear();
    let count = usize::from(down.body_count).min(WIRE_BODIES);
    for &[x_m, y_m, angle_rad, half_width_m, half_height_m] in &down.bodies[..count] {
        bodies.push(PlanarBody { x_m, y_m, angle_rad, half_width_m, half_height_m });
    }
}

/// A body's numbers on the wire.
fn wire_body(body: &PlanarBody) -> WireBody {
    [body.x_m, body.y_m, body.angle_rad, body.half_width_m, body.half_height_m]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_cross_the_wire_as_they_are() {
        let up = UpAxes::<2> {
            u: Vector::<2>::new(0.5, -1.25),
            seq: 7,
            sum: Vector::<2>::new(3.0, 4.0),
            sent_at: Vector::<2>::new(0.01, 0.096),
        };
        let frame = up_frame(&up, 350, 12);
        assert_eq!(frame.u, [0.5, -1.25, 0.0], "the unused axis is 0");
        assert_eq!(up_message::<2>(&frame), up);
        let answer = Answer::<2> {
            down: DownAxes { v: Vector::<2>::new(-0.5, 2.0), emitted_before: 9.5 },
            work_j: 1e-3,
            finite: true,
        };
        let mut shown = PlanarBodies::new();
        for i in 0..8 {
            shown.push(PlanarBody { x_m: i as f32, ..PlanarBody::default() });
        }
        let down = down_frame(&answer, 12, &shown);
        assert_eq!(super::answer::<2>(&down), answer);
        let mut back = PlanarBodies::new();
        bodies(&down, &mut back);
        assert_eq!(back.as_slice(), &shown.as_slice()[..WIRE_BODIES], "the first six bodies");
        // a peer that calls a NaN finite is not believed
        let lying = AxesDown { emitted_before: f64::NAN, ..down };
        assert!(!super::answer::<2>(&lying).finite);
        assert!(!super::answer::<2>(&AxesDown { finite: false, ..down }).finite);
        let blown_up = Answer { finite: false, ..answer };
        assert!(!super::answer::<2>(&down_frame(&blown_up, 12, &shown)).finite, "the VE's word carried");
        let overcounted = AxesDown { body_count: 200, ..down };
        bodies(&overcounted, &mut back);
        assert_eq!(back.as_slice().len(), WIRE_BODIES);
    }
}
