//! The planar five-bar linkage of a pantograph haptic device.

use super::{Kinematics, VelocityProduct};
use libm::{sincos, sqrt};

/// A symmetric planar five-bar linkage (a pantograph): two motors on the base at
/// `(∓base/2, 0)`, each turning a proximal link of length `proximal_m` (its angle `q_i` from
/// the `+x` axis); two distal links of length `distal_m` join the proximal links' ends at the
/// end effector, on the `+y` side of the line through the elbows (the working branch). The
/// workspace is where the distal links reach (elbows at most `2·distal_m` apart) with the
/// left elbow left of the right one (the proximal links not crossed over).
///
/// ```
/// use haptic_hal::kinematics::{FiveBar, Kinematics};
/// let linkage = FiveBar::haply_like();
/// let home = linkage.home();
/// let x = linkage.forward(&home).unwrap();
/// assert!(x[0].abs() < 1e-12 && x[1] > 0.0); // on the axis of symmetry, in front of the base
/// assert!(linkage.forward(&[1.0, 2.2]).is_none()); // the proximal links crossed over
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FiveBar {
    /// Distance between the two motor axes, m.
    pub base_m: f64,
    /// Length of each proximal (motor) link, m.
    pub proximal_m: f64,
    /// Length of each distal link, m.
    pub distal_m: f64,
}

/// Where the linkage is, from its joint angles: the elbows and the end effector.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pose {
    elbows: [[f64; 2]; 2],
    tip: [f64; 2],
    /// Each elbow's proximal link direction rotated a quarter turn (`∂elbow/∂q`).
    tangents: [[f64; 2]; 2],
}

impl FiveBar {
    /// A Haply-2DIY-like geometry: motors 38 mm apart, 70 mm proximal and 100 mm distal links
    /// (the proportions of the desktop pantographs labs build; a board's own linkage is given
    /// by its measured lengths).
    #[must_use]
    pub const fn haply_like() -> Self {
        Self { base_m: 0.038, proximal_m: 0.07, distal_m: 0.10 }
    }

    /// A pose in the middle of the workspace: the proximal links spread 60° outwards of
    /// straight up, the end effector on the axis of symmetry (96 mm in front of the base for
    /// [`haply_like`](Self::haply_like), 70 mm short of full reach).
    #[must_use]
    pub fn home(&self) -> [f64; 2] {
        let spread = core::f64::consts::FRAC_PI_3;
        [core::f64::consts::FRAC_PI_2 + spread, core::f64::consts::FRAC_PI_2 - spread]
    }

    fn pose(&self, q: &[f64; 2]) -> Option<Pose> {
        let r = self.proximal_m;
        let base = [-0.5 * self.base_m, 0.5 * self.base_m];
        let (s0, c0) = sincos(q[0]);
        let (s1, c1) = sincos(q[1]);
        let (left, right) = ([base[0] + r * c0, r * s0], [base[1] + r * c1, r * s1]);
        let tangent = |s: f64, c: f64| [-r * s, r * c];
        // the tip is on the perpendicular bisector of the elbows, `h` from their midpoint
        let (dx, dy) = (right[0] - left[0], right[1] - left[1]);
        let d2 = dx * dx + dy * dy;
        let h2 = self.distal_m * self.distal_m - 0.25 * d2;
        if !(dx > 0.0 && h2 > 0.0) {
            return None;
        }
        let scale = sqrt(h2 / d2);
        // the working branch: the bisector's direction (−dy, dx), the `+y` side when the
        // right elbow is to the right of the left one
        let tip = [0.5 * (left[0] + right[0]) - scale * dy, 0.5 * (left[1] + right[1]) + scale * dx];
        Some(Pose { elbows: [left, right], tip, tangents: [tangent(s0, c0), tangent(s1, c1)] })
    }

    /// The loop-closure constraints `(tip − elbow_i)·(d tip − d elbow_i) = 0` as `A·d tip = c`:
    /// `A`'s rows are the distal links, and `A` is singular where they are collinear.
    fn solve(pose: &Pose, rhs: [f64; 2]) -> Option<[f64; 2]> {
        let a = [
            [pose.tip[0] - pose.elbows[0][0], pose.tip[1] - pose.elbows[0][1]],
            [pose.tip[0] - pose.elbows[1][0], pose.tip[1] - pose.elbows[1][1]],
        ];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        if det.is_nan() || det.abs() <= 1e-12 * (a[0][0] * a[0][0] + a[0][1] * a[0][1]) {
            return None;
        }
        Some([(rhs[0] * a[1][1] - a[0][1] * rhs[1]) / det, (a[0][0] * rhs[1] - a[1][0] * rhs[0]) / det])
    }

    fn distal(pose: &Pose, i: usize) -> [f64; 2] {
        [pose.tip[0] - pose.elbows[i][0], pose.tip[1] - pose.elbows[i][1]]
    }

    /// `J̇·q̇` in closed form (the loop-closure constraints differentiated twice); `None`
    /// where the linkage cannot close or is singular.
    fn velocity_product_at(pose: &Pose, j: &[[f64; 2]; 2], q_dot: &[f64; 2]) -> Option<[f64; 2]> {
        let tip_dot = [j[0][0] * q_dot[0] + j[0][1] * q_dot[1], j[1][0] * q_dot[0] + j[1][1] * q_dot[1]];
        let rhs = core::array::from_fn(|i| {
            let d = Self::distal(pose, i);
            let t = pose.tangents[i];
            // the elbow's centripetal acceleration, −r·(cos q, sin q)·q̇², and the distal
            // link's relative velocity squared
            let centripetal = [-t[1] * q_dot[i] * q_dot[i], t[0] * q_dot[i] * q_dot[i]];
            let rel = [tip_dot[0] - t[0] * q_dot[i], tip_dot[1] - t[1] * q_dot[i]];
            d[0] * centripetal[0] + d[1] * centripetal[1] - (rel[0] * rel[0] + rel[1] * rel[1])
        });
        Self::solve(pose, rhs)
    }

    fn jacobian_at(&self, pose: &Pose) -> Option<[[f64; 2]; 2]> {
        // column i: A·∂tip/∂q_i = e_i·(distal_i · tangent_i), with A⁻¹ in closed form
        let (d0, d1) = (Self::distal(pose, 0), Self::distal(pose, 1));
        let det = d0[0] * d1[1] - d0[1] * d1[0];
        if det.is_nan() || det.abs() <= 1e-12 * (d0[0] * d0[0] + d0[1] * d0[1]) {
            return None;
        }
        let inverse = 1.0 / det;
        let dot0 = (d0[0] * pose.tangents[0][0] + d0[1] * pose.tangents[0][1]) * inverse;
        let dot1 = (d1[0] * pose.tangents[1][0] + d1[1] * pose.tangents[1][1]) * inverse;
        Some([[d1[1] * dot0, -d0[1] * dot1], [-d1[0] * dot0, d0[0] * dot1]])
    }

    /// The manipulability `|det J|`, m²/rad²: zero at a singular pose.
    #[must_use]
    pub fn manipulability(&self, q: &[f64; 2]) -> Option<f64> {
        let j = self.jacobian(q)?;
        Some((j[0][0] * j[1][1] - j[0][1] * j[1][0]).abs())
    }
}

impl VelocityProduct<2, 2> for FiveBar {
    fn velocity_product(&self, q_rad: &[f64; 2], q_dot_rad_s: &[f64; 2]) -> Option<[f64; 2]> {
        let pose = self.pose(q_rad)?;
        Self::velocity_product_at(&pose, &self.jacobian_at(&pose)?, q_dot_rad_s)
    }

    /// One pose for all three.
    fn with_velocity_product(
        &self,
        q_rad: &[f64; 2],
        q_dot_rad_s: &[f64; 2],
    ) -> Option<([f64; 2], [[f64; 2]; 2], [f64; 2])> {
        let pose = self.pose(q_rad)?;
        let j = self.jacobian_at(&pose)?;
        Some((pose.tip, j, Self::velocity_product_at(&pose, &j, q_dot_rad_s)?))
    }
}

impl Kinematics<2, 2> for FiveBar {
    fn forward(&self, q_rad: &[f64; 2]) -> Option<[f64; 2]> {
        self.pose(q_rad).map(|p| p.tip)
    }

    fn jacobian(&self, q_rad: &[f64; 2]) -> Option<[[f64; 2]; 2]> {
        self.jacobian_at(&self.pose(q_rad)?)
    }

    fn forward_and_jacobian(&self, q_rad: &[f64; 2]) -> Option<([f64; 2], [[f64; 2]; 2])> {
        let pose = self.pose(q_rad)?;
        Some((pose.tip, self.jacobian_at(&pose)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use libm::{cos, sin};

    const LINKAGE: FiveBar = FiveBar::haply_like();

    #[test]
    fn known_poses_match_the_closed_form() {
        // proximal links straight up: elbows at (∓b/2, r), tip on the axis at r + √(l² − b²/4)
        let up = [core::f64::consts::FRAC_PI_2; 2];
        let tip = LINKAGE.forward(&up).unwrap();
        let (b, r, l) = (LINKAGE.base_m, LINKAGE.proximal_m, LINKAGE.distal_m);
        assert!(tip[0].abs() < 1e-15);
        assert!((tip[1] - (r + sqrt(l * l - 0.25 * b * b))).abs() < 1e-15);
        // mirror symmetry: swapping q1 ↔ π − q2 mirrors the tip in x
        let q = [2.1, 0.7];
        let (a, m) = (
            LINKAGE.forward(&q).unwrap(),
            LINKAGE.forward(&[core::f64::consts::PI - q[1], core::f64::consts::PI - q[0]]).unwrap(),
        );
        assert!((a[0] + m[0]).abs() < 1e-15 && (a[1] - m[1]).abs() < 1e-15);
        // every distal link has its length
        let pose = LINKAGE.pose(&q).unwrap();
        for i in 0..2 {
            let d = FiveBar::distal(&pose, i);
            assert!((sqrt(d[0] * d[0] + d[1] * d[1]) - l).abs() < 1e-15);
        }
    }

    #[test]
    fn both_at_once_are_each_alone() {
        let q_dot = [0.7, -1.3];
        for q in [[2.1, 0.7], LINKAGE.home(), [1.0, 2.2]] {
            let separate = LINKAGE.forward(&q).zip(LINKAGE.jacobian(&q));
            assert_eq!(LINKAGE.forward_and_jacobian(&q), separate);
            let all = separate.zip(LINKAGE.velocity_product(&q, &q_dot)).map(|((x, j), a)| (x, j, a));
            assert_eq!(LINKAGE.with_velocity_product(&q, &q_dot), all);
        }
    }

    #[test]
    fn the_jacobian_and_the_velocity_product_match_finite_differences() {
        let h = 1e-6;
        for q in [[2.1, 0.7], [1.9, 1.2], [2.6, 0.4], LINKAGE.home()] {
            let j = LINKAGE.jacobian(&q).unwrap();
            for c in 0..2 {
                let (mut plus, mut minus) = (q, q);
                plus[c] += h;
                minus[c] -= h;
                let (p, m) = (LINKAGE.forward(&plus).unwrap(), LINKAGE.forward(&minus).unwrap());
                for r in 0..2 {
                    let fd = (p[r] - m[r]) / (2.0 * h);
                    assert!((j[r][c] - fd).abs() < 1e-8, "J[{r}][{c}] at {q:?}: {} vs {fd}", j[r][c]);
                }
            }
            // J̇·q̇ is the second derivative of the tip along a constant joint velocity
            let q_dot = [1.3, -0.8];
            let e = 1e-4;
            let at = |s: f64| LINKAGE.forward(&[q[0] + s * q_dot[0], q[1] + s * q_dot[1]]).unwrap();
            let (p, o, m) = (at(e), at(0.0), at(-e));
            let product = LINKAGE.velocity_product(&q, &q_dot).unwrap();
            for r in 0..2 {
                let fd = (p[r] - 2.0 * o[r] + m[r]) / (e * e);
                assert!(
                    (product[r] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                    "J̇q̇[{r}] at {q:?}: {} vs {fd}",
                    product[r]
                );
            }
        }
    }

    #[test]
    fn a_stretched_arm_is_singular_and_an_open_pose_is_refused() {
        // the proximal links crossed over (the left elbow right of the right one): the
        // linkage would have to pass through its elbows meeting
        let open = [1.0, 2.2];
        assert!(LINKAGE.forward(&open).is_none() && LINKAGE.jacobian(&open).is_none());
        // the left arm stretched straight (distal link along its proximal link): the tip
        // cannot move along that arm by turning q1, so det J = 0
        let (b, r, l) = (LINKAGE.base_m, LINKAGE.proximal_m, LINKAGE.distal_m);
        let stretched = |q1: f64| {
            let tip = [-0.5 * b + (r + l) * cos(q1), (r + l) * sin(q1)];
            // the right elbow: r from its motor, l from the tip (two circles' intersection)
            let centre = [0.5 * b, 0.0];
            let (dx, dy) = (tip[0] - centre[0], tip[1] - centre[1]);
            let d = sqrt(dx * dx + dy * dy);
            let along = (r * r - l * l + d * d) / (2.0 * d);
            let off = sqrt(r * r - along * along);
            [-1.0, 1.0].into_iter().find_map(|side: f64| {
                let e = [
                    centre[0] + along * dx / d - side * off * dy / d,
                    centre[1] + along * dy / d + side * off * dx / d,
                ];
                let q = [q1, libm::atan2(e[1], e[0] - centre[0])];
                let x = LINKAGE.forward(&q)?;
                ((x[0] - tip[0]).abs() < 1e-9 && (x[1] - tip[1]).abs() < 1e-9).then_some(q)
            })
        };
        let found = [1.3, 1.2, 1.1, 1.0].into_iter().find_map(stretched);
        let q = found.expect("a stretched pose on the working branch");
        let home = LINKAGE.manipulability(&LINKAGE.home()).unwrap();
        assert!(LINKAGE.manipulability(&q).unwrap() < 1e-9 * home);
    }
}
