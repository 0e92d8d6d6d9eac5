//! Small geometric helpers shared by the leaves and the planning nodes.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};

/// The robot base frame R expressed in the board frame B.
pub fn board_from_base() -> Isometry3<f64> {
    cablebt_core::frames::base_from_board().inverse()
}

/// The TCP orientation with the tool facing down onto the board (T's z = -B's z)
/// and T's x (where a cable held across the fingers runs) along `heading_rad`
/// in B.
pub fn tool_down(heading_rad: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading_rad)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
}

/// A TCP pose in B at `position` with the tool down and heading `heading_rad`.
pub fn tool_down_pose(position: Vector3<f64>, heading_rad: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(position), tool_down(heading_rad))
}

/// The unit vector in the plane at angle `yaw_rad`.
pub fn planar(yaw_rad: f64) -> Vector2<f64> {
    Vector2::new(yaw_rad.cos(), yaw_rad.sin())
}

/// Rotates `v` a quarter turn counter-clockwise.
pub fn left_normal(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// `v`'s direction, or `fallback` if `v` is (nearly) zero.
pub fn unit_or(v: Vector2<f64>, fallback: Vector2<f64>) -> Vector2<f64> {
    let n = v.norm();
    if n < 1e-9 { fallback } else { v / n }
}

/// The heading of T's x axis of a pose, projected on the board plane, rad.
pub fn heading_of(pose: &Isometry3<f64>) -> f64 {
    let x = pose.rotation * Vector3::x();
    x.y.atan2(x.x)
}

/// Interpolates between two poses: positions linearly, rotations by slerp.
pub fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, s: f64) -> Isometry3<f64> {
    let t = a.translation.vector.lerp(&b.translation.vector, s);
    let r = a.rotation.slerp(&b.rotation, s);
    Isometry3::from_parts(Translation3::from(t), r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tool_down_axes() {
        let r = tool_down(std::f64::consts::FRAC_PI_2);
        assert!((r * Vector3::z() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        assert!((r * Vector3::x() - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
        let p = tool_down_pose(Vector3::zeros(), 0.7);
        assert!((heading_of(&p) - 0.7).abs() < 1e-12);
    }
}
