//! The fingers' shape as the cable meets it: boxes with the edges along their
//! length rounded (see `sim/README.md`, "Fingers and grip").

use nalgebra::{Point3, Vector3};
use parry3d_f64::shape::ConvexPolyhedron;

/// Points of a quarter arc on each rounded vertical edge of a finger.
const FINGER_EDGE_ARC_POINTS: usize = 6;

/// A finger as the cable meets it: the box of `half_extents` with its four
/// edges along z (the fingers' length) rounded to
/// [`FINGER_EDGE_RADIUS_M`](cablebt_core::spec::sim_model::FINGER_EDGE_RADIUS_M),
/// as a convex polyhedron.
pub fn rounded_finger(half_extents: &Vector3<f64>) -> Option<ConvexPolyhedron> {
    let rho = cablebt_core::spec::sim_model::FINGER_EDGE_RADIUS_M
        .min(half_extents.x)
        .min(half_extents.y);
    let (cx, cy) = (half_extents.x - rho, half_extents.y - rho);
    let mut points = Vec::with_capacity(8 * (FINGER_EDGE_ARC_POINTS + 1));
    for (qx, qy, a0) in [
        (1.0, 1.0, 0.0),
        (-1.0, 1.0, 0.5),
        (-1.0, -1.0, 1.0),
        (1.0, -1.0, 1.5),
    ] {
        for k in 0..=FINGER_EDGE_ARC_POINTS {
            let a = std::f64::consts::PI * (a0 + 0.5 * k as f64 / FINGER_EDGE_ARC_POINTS as f64);
            let (x, y) = (qx * cx + rho * a.cos(), qy * cy + rho * a.sin());
            for z in [-half_extents.z, half_extents.z] {
                points.push(Point3::new(x, y, z));
            }
        }
    }
    ConvexPolyhedron::from_convex_hull(&points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use cablebt_core::spec;
    use parry3d_f64::query::PointQuery;
    use parry3d_f64::shape::Shape;

    #[test]
    fn the_rounded_finger_keeps_the_box_extents_and_cuts_its_long_edges_only() {
        let h = Vector3::new(0.010, 0.004, 0.025);
        let finger = rounded_finger(&h).expect("a hull");
        let aabb = finger.compute_local_aabb();
        assert!((aabb.maxs.coords - h).norm() < 1e-12, "{aabb:?}");
        assert!((aabb.mins.coords + h).norm() < 1e-12, "{aabb:?}");
        let rho = spec::sim_model::FINGER_EDGE_RADIUS_M;
        // A long edge's corner point lies outside, by the fillet's gap on the
        // diagonal, (sqrt 2 - 1) rho, less the chords' sag.
        let corner = Point3::new(h.x, h.y, 0.0);
        let gap = finger.distance_to_local_point(&corner, true);
        let want = (2f64.sqrt() - 1.0) * rho;
        assert!((gap - want).abs() < 0.05 * want, "{gap} vs {want}");
        // Mid-face points and the tip's face are where the box's are.
        for p in [
            Point3::new(0.0, h.y, 0.0),
            Point3::new(h.x, 0.0, 0.0),
            Point3::new(0.0, 0.0, h.z),
            Point3::new(h.x - rho, h.y - 0.001, h.z),
        ] {
            assert!(finger.distance_to_local_point(&p, true) < 1e-9, "{p:?}");
        }
    }
}
