//! Coulomb friction in a contact's tangent plane, solved exactly against a wave port.
//!
//! A port behind the impedance `B` (compliance `C = B⁻¹`) pressed on a surface with unit
//! normal `n` by the push `φ ≥ 0` meets a traction `f_t ⟂ n` with `|f_t| ≤ μ·φ`: it sticks
//! (no tangential velocity) while the traction that holds it still is inside that disc, and
//! slides otherwise, the traction on the disc's rim along the sliding velocity (the port
//! pushes the surface the way it slides, so the surface takes in `ẋᵀ·f_t = μ·φ·|ẋ_t| ≥ 0`).
//!
//! With `P = I − n·nᵀ`, `a = P·C·q` the tangential velocity without traction (`q` the force
//! source less the normal force) and `A = P·C·P`, the tangential velocity under the traction
//! `f_t` is `ẋ_t = a − A·f_t`. Sliding at `ẋ_t = λ·s`, `f_t = μφ·s` (`|s| = 1`, `λ > 0`) is
//! `(λ·P + μφ·A)·s = a`: `|s(λ)|` falls monotonically in `λ` from `|g|/μφ` at `λ = 0` (`g`
//! the sticking traction) to at most 1 at `λ = |a|`, so the slip speed is one bracketed root.
//! The matrices are made regular along `n` by `n·nᵀ`, which leaves tangent solutions
//! tangent.

use super::{Matrix, Vector};

/// Bisections of the slip speed's bracket: enough to reach the last bit of `f64`.
const BISECTIONS: u32 = 80;

/// The traction `f_t` (tangent to `normal`, at most `limit_n` long) on a port whose
/// tangential velocity without it is `P·compliance·source`, and which meets it through
/// `compliance`.
pub(super) fn traction<const N: usize>(
    normal: &Vector<N>,
    compliance: &Matrix<N>,
    source: &Vector<N>,
    limit_n: f64,
) -> Vector<N> {
    if limit_n.is_nan() || limit_n <= 0.0 || N < 2 {
        return Vector::zeros();
    }
    let along = normal * normal.transpose();
    let projection = Matrix::<N>::identity() - along;
    let free = projection * compliance * source;
    let tangential = projection * compliance * projection;
    let solve =
        |slip: f64| (tangential * limit_n + projection * slip + along).try_inverse().map(|m| m * free);
    // sticking: the traction that stops the tangential motion, if it is within the disc
    let Some(stick) = (tangential + along).try_inverse().map(|m| m * free) else {
        return Vector::zeros();
    };
    if stick.norm() <= limit_n {
        return stick;
    }
    // sliding: the slip speed λ at which |s(λ)| = 1, bracketed by [0, |a|]
    let (mut low, mut high) = (0.0, free.norm());
    for _ in 0..BISECTIONS {
        let middle = 0.5 * (low + high);
        if middle <= low || middle >= high {
            break;
        }
        match solve(middle) {
            Some(s) if s.norm() > 1.0 => low = middle,
            _ => high = middle,
        }
    }
    solve(high).and_then(|s| s.try_normalize(0.0)).map_or_else(Vector::zeros, |s| s * limit_n)
}

/// The traction of a port sliding at `velocity` on a surface of unit `normal` against a
/// friction of `limit_n`: `limit_n` along the tangential velocity (none without one).
pub(super) fn sliding<const N: usize>(normal: &Vector<N>, velocity: &Vector<N>, limit_n: f64) -> Vector<N> {
    let tangential = velocity - normal * normal.dot(velocity);
    tangential.try_normalize(0.0).map_or_else(Vector::zeros, |s| s * limit_n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tangential velocity under the traction, `P·C·(source − f_t)`.
    fn slip<const N: usize>(n: &Vector<N>, c: &Matrix<N>, source: &Vector<N>, f_t: &Vector<N>) -> Vector<N> {
        let p = Matrix::<N>::identity() - n * n.transpose();
        p * c * (source - f_t)
    }

    #[test]
    fn an_isotropic_port_sticks_inside_the_disc_and_slides_on_its_rim() {
        // C = I/b: the tangential source itself is the traction that holds the port
        let (n, c) = (Vector::<2>::new(0.0, 1.0), Matrix::<2>::identity() / 10.0);
        let held = traction(&n, &c, &Vector::<2>::new(0.3, -2.0), 0.5);
        assert!((held - Vector::<2>::new(0.3, 0.0)).norm() < 1e-12, "{held:?}");
        let sliding = traction(&n, &c, &Vector::<2>::new(-0.8, -2.0), 0.5);
        assert!((sliding - Vector::<2>::new(-0.5, 0.0)).norm() < 1e-12, "{sliding:?}");
        // the slip speed is what the rest of the source drives, (0.8 − 0.5)/b
        let v = slip(&n, &c, &Vector::<2>::new(-0.8, -2.0), &sliding);
        assert!((v - Vector::<2>::new(-0.03, 0.0)).norm() < 1e-12, "{v:?}");
        assert_eq!(traction(&n, &c, &Vector::<2>::new(0.3, -2.0), 0.0), Vector::<2>::zeros());
        assert_eq!(
            traction(&Vector::<1>::new(1.0), &Matrix::<1>::new(0.1), &Vector::<1>::new(1.0), 1.0)[0],
            0.0
        );
    }

    #[test]
    fn under_a_coupled_compliance_the_traction_sticks_or_slides_along_the_slip_on_the_rim() {
        // a spread of SPD compliances, normals and sources in space; each traction is in the
        // tangent plane and the disc, and either stops the port or lies on the rim along its
        // slip (which then dissipates)
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (mut stuck, mut slid) = (0, 0);
        for _ in 0..2000 {
            let l = Matrix::<3>::from_fn(|_, _| next());
            let c = l * l.transpose() + Matrix::<3>::identity() * 0.05;
            let n = Vector::<3>::from_fn(|_, _| next()).normalize();
            let source = Vector::<3>::from_fn(|_, _| 3.0 * next());
            let limit = 0.5 + next().abs();
            let f_t = traction(&n, &c, &source, limit);
            let v = slip(&n, &c, &source, &f_t);
            assert!(f_t.dot(&n).abs() < 1e-9 * (1.0 + f_t.norm()), "not tangent: {f_t:?}");
            assert!(f_t.norm() <= limit * (1.0 + 1e-12), "outside the disc: {} > {limit}", f_t.norm());
            assert!(v.dot(&f_t) >= -1e-12, "the surface gave out energy: {}", v.dot(&f_t));
            if v.norm() < 1e-9 * (1.0 + source.norm()) {
                stuck += 1;
            } else {
                slid += 1;
                assert!((f_t.norm() / limit - 1.0).abs() < 1e-9, "sliding inside the rim");
                let cos = v.dot(&f_t) / (v.norm() * f_t.norm());
                assert!(cos > 1.0 - 1e-9, "sliding across the traction: cos {cos}");
            }
        }
        // both regimes were exercised
        assert!(stuck > 100 && slid > 100, "stuck {stuck}, slid {slid}");
    }
}
