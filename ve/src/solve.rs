//! The generic solver of the wave port's algebraic loop.
//!
//! Through the wave port (eq. 9) the environment is driven by the force source
//! `w = √(2b)·u_r` behind the impedance `b`: the port's velocity `ẋ` and force `f` satisfy
//! `b·ẋ + f(ẋ) = w`, where `f(ẋ)` is the environment's answer to a trial step at `ẋ`. For a
//! passive environment evaluated at the end of the step, `f` is non-decreasing in `ẋ` (moving
//! faster into it never pulls less), so `g(ẋ) = b·ẋ + f(ẋ) − w` is increasing with slope at
//! least `b` and has exactly one root, possibly inside a jump of `f` (a damper that switches
//! on at a surface). An environment whose force falls with velocity somewhere (a detent's
//! discrete gradient) keeps one root as long as `b` exceeds that fall's steepest slope; the
//! solver still returns a root whenever `f` is bounded or grows at most linearly.
//!
//! [`wave_port`] brackets the root by doubling steps from the free-motion velocity `w/b` and
//! bisects the bracket down to adjacent floating-point numbers. It returns the force as
//! `w − b·ẋ`, so the loop equation holds to rounding; off a jump that force equals the trial
//! force to the bracket's width, on a jump it lies inside the jump, as the wall's closed form
//! does.

/// Most bisection steps: enough to narrow any finite bracket to adjacent doubles.
const MAX_BISECTIONS: u32 = 2_200;
/// Most bracket doublings before giving up on a root (the force then grows faster than
/// any passive environment's).
const MAX_DOUBLINGS: u32 = 1_100;

/// The port's `(ẋ, f)` with `b·ẋ + f = w`, `f` from `force(ẋ)` (a trial step).
///
/// `b` must be positive. If `force` returns NaN, or no root is found, the answer is NaN,
/// which the run's checks then catch.
///
/// ```
/// use haptic_ve::solve::wave_port;
/// // a linear damper f = 2·ẋ behind b = 1.5: ẋ = w / 3.5
/// let (velocity, force) = wave_port(|v| 2.0 * v, 0.7, 1.5);
/// assert!((velocity - 0.2).abs() < 1e-15 && (force - 0.4).abs() < 1e-15);
/// ```
pub fn wave_port<F: Fn(f64) -> f64>(force: F, w: f64, b: f64) -> (f64, f64) {
    let velocity = increasing_root(|v| b * v + force(v) - w, w / b);
    (velocity, w - b * velocity)
}

/// The root of a non-decreasing `g`, or the point where it jumps across zero: bracketed by
/// doubling steps from `guess`, then bisected to adjacent floating-point numbers. NaN if `g`
/// is NaN on the way or does not cross zero.
pub fn increasing_root<G: Fn(f64) -> f64>(g: G, guess: f64) -> f64 {
    let at_guess = g(guess);
    if at_guess == 0.0 {
        return guess;
    }
    if !at_guess.is_finite() {
        return f64::NAN;
    }
    // bracket: `low` with g < 0, `high` with g > 0
    let direction = if at_guess > 0.0 { -1.0 } else { 1.0 };
    let mut width = guess.abs().max(1.0) * 1e-3;
    let mut far = guess + direction * width;
    let mut doublings = 0;
    while g(far) * at_guess > 0.0 {
        width *= 2.0;
        far = guess + direction * width;
        doublings += 1;
        if doublings > MAX_DOUBLINGS || !far.is_finite() {
            return f64::NAN;
        }
    }
    let (mut low, mut high) = if at_guess > 0.0 { (far, guess) } else { (guess, far) };
    for _ in 0..MAX_BISECTIONS {
        let mid = 0.5 * (low + high);
        if mid <= low || mid >= high {
            break;
        }
        let at_mid = g(mid);
        if at_mid == 0.0 {
            return mid;
        }
        if at_mid.is_nan() {
            return f64::NAN;
        }
        if at_mid < 0.0 {
            low = mid;
        } else {
            high = mid;
        }
    }
    // the end of the bracket that balances better (on a jump, both sit at it)
    if g(low).abs() <= g(high).abs() {
        low
    } else {
        high
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_forces_are_solved_to_rounding() {
        for &(c, w, b) in &[(0.0, 1.0, 1.5), (5.0, -2.0, 0.2), (1e4, 3.0, 1.5), (0.5, 0.0, 1.0)] {
            let (v, f) = wave_port(|v| c * v + 0.1, w, b);
            let exact = (w - 0.1) / (b + c);
            assert!((v - exact).abs() <= 1e-12 * exact.abs().max(1.0), "c={c} w={w}: {v} vs {exact}");
            assert!((b * v + f - w).abs() < 1e-12);
        }
    }

    #[test]
    fn a_jump_is_met_at_its_edge_with_the_force_inside_it() {
        // f = 0 below ẋ = 1, f = 3 + ẋ above: w = 3 falls into the jump at ẋ = 1 (b = 1)
        let (v, f) = wave_port(|v| if v > 1.0 { 3.0 + v } else { 0.0 }, 3.0, 1.0);
        assert!((v - 1.0).abs() < 1e-12, "{v}");
        assert!((0.0..=4.0).contains(&f) && (v + f - 3.0).abs() < 1e-12);
    }

    #[test]
    fn coulomb_friction_sticks_inside_its_band() {
        let coulomb = |v: f64| 0.4 * v.signum() * f64::from(u8::from(v != 0.0));
        let (v, f) = wave_port(coulomb, 0.3, 1.5);
        assert!(v.abs() < 1e-12 && (f - 0.3).abs() < 1e-12, "{v} {f}");
        let (v, _) = wave_port(coulomb, 1.0, 1.5);
        assert!((v - 0.4).abs() < 1e-12, "{v}");
    }

    #[test]
    fn nan_and_runaway_forces_give_nan() {
        assert!(wave_port(|_| f64::NAN, 1.0, 1.0).0.is_nan());
        assert!(wave_port(|v| -v, 1.0, 1.0).0.is_nan(), "no root: g is constant");
    }
}
