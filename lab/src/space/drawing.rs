//! What a recording's 3D scene draws of each multi-axis device: its links at given joint
//! angles, in metres (`z = 0` for the planar pantograph).

use haptic_hal::kinematics::FiveBar;

/// A device's links, each from one point to another.
pub(crate) type Links = Vec<[[f64; 3]; 2]>;

/// How a device's links are drawn from its joint angles and its end effector's position.
pub(crate) type Draw<'a, const N: usize> = &'a dyn Fn(&[f64; N], &[f64; N]) -> Links;

/// `v` in space: padded with zeros to three coordinates.
pub(crate) fn in_space<const N: usize>(v: &[f64; N]) -> [f64; 3] {
    core::array::from_fn(|i| v.get(i).copied().unwrap_or(0.0))
}

/// The pantograph: the base between the motors, each proximal link to its elbow, each
/// distal link from the elbow to the end effector.
pub(crate) fn pantograph(linkage: FiveBar) -> impl Fn(&[f64; 2], &[f64; 2]) -> Links {
    move |q, tip| {
        let half = 0.5 * linkage.base_m;
        let tip = in_space(tip);
        let mut links = vec![[[-half, 0.0, 0.0], [half, 0.0, 0.0]]];
        for (motor_x, angle) in [-half, half].into_iter().zip(q) {
            let (sin, cos) = angle.sin_cos();
            let elbow = [motor_x + linkage.proximal_m * cos, linkage.proximal_m * sin, 0.0];
            links.extend([[[motor_x, 0.0, 0.0], elbow], [elbow, tip]]);
        }
        links
    }
}

/// The Cartesian device: its three axes' travel from the origin, `x`, then `y`, then `z`.
pub(crate) fn cartesian(_: &[f64; 3], tip: &[f64; 3]) -> Links {
    let [x, y, z] = *tip;
    vec![[[0.0; 3], [x, 0.0, 0.0]], [[x, 0.0, 0.0], [x, y, 0.0]], [[x, y, 0.0], [x, y, z]]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_hal::kinematics::Kinematics;

    /// Every distal link of the pantograph's drawing is as long as the linkage's: the drawn
    /// elbows are where the kinematics put them.
    #[test]
    fn the_drawn_pantograph_closes() {
        let linkage = FiveBar::haply_like();
        let q = linkage.home();
        let tip = linkage.forward(&q).unwrap();
        let links = pantograph(linkage)(&q, &tip);
        let length = |[a, b]: [[f64; 3]; 2]| (0..3).map(|i| (b[i] - a[i]).powi(2)).sum::<f64>().sqrt();
        assert_eq!(links.len(), 5);
        assert!((length(links[1]) - linkage.proximal_m).abs() < 1e-12);
        assert!((length(links[2]) - linkage.distal_m).abs() < 1e-12, "{links:?}");
        assert!((length(links[4]) - linkage.distal_m).abs() < 1e-12, "{links:?}");
    }
}
