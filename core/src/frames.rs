//! Fixed frames of the cell and conversions between them.
//!
//! Names say which frame a quantity is in (`tcp_in_base`) or which way a
//! transform maps (`base_from_board` maps board coordinates to base coordinates).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::spec;
use crate::task::Pose2D;

/// The board frame B expressed in the robot base frame R.
pub fn base_from_board() -> Isometry3<f64> {
    let [x, y, z] = spec::base::BOARD_ORIGIN_IN_BASE_M;
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
}

/// The nominal camera frame C expressed in B (looking straight down).
pub fn board_from_camera_nominal() -> Isometry3<f64> {
    let [x, y, z] = spec::camera_mount::ORIGIN_IN_BOARD_M;
    // C x = B x, C y = -B y, C z = -B z: a half turn about x.
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    Isometry3::from_parts(Translation3::new(x, y, z), rotation)
}

/// The fixture frame F of a fixture at `pose`, expressed in B.
pub fn board_from_fixture(pose: &Pose2D) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(pose.x, pose.y, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), pose.yaw),
    )
}

/// A point given in a fixture's frame, expressed in B.
pub fn fixture_point_in_board(pose: &Pose2D, point_in_fixture: Point3<f64>) -> Point3<f64> {
    board_from_fixture(pose) * point_in_fixture
}

/// Wraps an angle into (-pi, pi].
pub fn wrap_angle(angle_rad: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut a = angle_rad.rem_euclid(two_pi);
    if a > std::f64::consts::PI {
        a -= two_pi;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_looks_down_with_flipped_y() {
        let c = board_from_camera_nominal();
        let forward = c * Vector3::z();
        let down = c * Vector3::y();
        assert!((forward - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        assert!((down - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
    }
}
