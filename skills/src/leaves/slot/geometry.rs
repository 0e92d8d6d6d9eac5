//! The slot primitive's plane geometry, in the slot's own frame S: origin at
//! the slot's centre, x along its axis away from the previous fixture, y to
//! the left. Pure functions, tested on their own.

use cablebt_core::spec;
use nalgebra::Vector2;

/// Distance of a point from the slot's footprint (both walls and the channel
/// between them), m; 0 inside it.
pub fn footprint_distance(p: Vector2<f64>) -> f64 {
    let dx = (p.x.abs() - spec::slot::HALF_LENGTH_M).max(0.0);
    let dy = (p.y.abs() - spec::slot::WALL_OUTER_Y_M).max(0.0);
    dx.hypot(dy)
}

/// Least distance of the segment `a`..`b` from the slot's footprint, m
/// (sampled every half millimetre).
pub fn segment_clearance(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let n = ((b - a).norm() / 5e-4).ceil().max(1.0) as usize;
    (0..=n)
        .map(|i| footprint_distance(a.lerp(&b, i as f64 / n as f64)))
        .fold(f64::INFINITY, f64::min)
}

/// The unit vector `v` turned by `angle` (counter-clockwise).
pub fn turned(v: Vector2<f64>, angle: f64) -> Vector2<f64> {
    let (s, c) = angle.sin_cos();
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// Signed angle from `a` to `b`, in (-pi, pi].
pub fn angle_between(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    (a.x * b.y - a.y * b.x).atan2(a.dot(&b))
}

/// The slide on the board beside the slot, radial from the anchor (the
/// previous fixture, where the held span comes from) so the cable runs
/// straight through the loosened fingers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadialSlide {
    /// Unit direction of the slide from the anchor, in S.
    pub direction: Vector2<f64>,
    /// Angle of the slide from the mouth's direction, rad (signed, CCW).
    pub angle_rad: f64,
    /// Where the slide starts (the span's present length from the anchor), in S.
    pub from: Vector2<f64>,
    /// Where it ends (at the far point's distance from the anchor), in S.
    pub to: Vector2<f64>,
}

/// The slide's line, on side `side` (+1 left of the axis, -1 right), at the
/// least angle from the mouth's direction `mouth_dir` (from `anchor` through
/// the middle of the near end) at which the fingers' footprint about the
/// line (`half_width` across it, `half_length` along it, both ends) keeps
/// `clearance` from the walls. The slide runs from distance `from_r` to
/// `to_r` from the anchor. None when no angle up to `max_angle` clears.
#[allow(clippy::too_many_arguments)]
pub fn radial_slide(
    anchor: Vector2<f64>,
    mouth_dir: Vector2<f64>,
    side: f64,
    from_r: f64,
    to_r: f64,
    half_width: f64,
    half_length: f64,
    clearance: f64,
    max_angle: f64,
) -> Option<RadialSlide> {
    let step = 0.25_f64.to_radians();
    let steps = (max_angle / step).ceil() as usize;
    (0..=steps).find_map(|i| {
        let angle = side * step * i as f64;
        let d = turned(mouth_dir, angle);
        let from = anchor + d * from_r;
        let to = anchor + d * to_r;
        let clear = segment_clearance(from - d * half_length, to + d * half_length);
        (clear >= half_width + clearance).then_some(RadialSlide {
            direction: d,
            angle_rad: angle,
            from,
            to,
        })
    })
}

/// The height the fingers must hold the span at, `reach` from the anchor, for
/// the straight span from the anchor (on the board, at `anchor_z`) to clear
/// the walls' tops by `margin` where it crosses the near end, `near` from the
/// anchor.
pub fn over_walls_height(anchor_z: f64, near: f64, reach: f64, margin: f64) -> f64 {
    let top = spec::slot::WALL_HEIGHT_M + margin;
    if near <= 1e-6 {
        return top;
    }
    anchor_z + (top - anchor_z) * (reach / near).max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn footprint_distance_outside_and_in() {
        assert_eq!(footprint_distance(Vector2::new(0.0, 0.0)), 0.0);
        let d = footprint_distance(Vector2::new(0.0, 0.022));
        assert!((d - 0.010).abs() < 1e-12, "{d}");
        let d = footprint_distance(Vector2::new(0.028, 0.016));
        assert!((d - 0.005).abs() < 1e-12, "{d}");
    }

    #[test]
    fn radial_slide_clears_the_walls() {
        // The example board: the clamp's exit 90 mm before the slot's centre
        // on its axis, the hand-off 40 mm from it, past the far end by 20 mm.
        let anchor = Vector2::new(-0.09, 0.0);
        let far = Vector2::new(0.045, 0.0);
        let s = radial_slide(
            anchor,
            Vector2::x(),
            1.0,
            0.04,
            (far - anchor).norm(),
            0.0105,
            0.010,
            0.003,
            1.2,
        )
        .expect("a clear line");
        let clear = segment_clearance(s.from, s.to);
        println!(
            "slide at {:.1} deg, {:.1} mm clear of the walls, ends {:.1} mm beside the axis",
            s.angle_rad.to_degrees(),
            clear * 1e3,
            s.to.y * 1e3
        );
        assert!(s.angle_rad > 0.0 && s.angle_rad < 0.5, "{}", s.angle_rad);
        assert!(clear >= 0.0135 - 1e-3);
        // One step less does not clear.
        let tighter = turned(Vector2::x(), s.angle_rad - 0.25_f64.to_radians());
        let c = segment_clearance(anchor + tighter * 0.03, anchor + tighter * 0.145);
        assert!(c < 0.0135, "{c}");
        // The right side mirrors the left.
        let r = radial_slide(
            anchor,
            Vector2::x(),
            -1.0,
            0.04,
            0.135,
            0.0105,
            0.010,
            0.003,
            1.2,
        )
        .expect("a clear line");
        assert!((r.angle_rad + s.angle_rad).abs() < 1e-12);
    }

    #[test]
    fn over_walls_height_grows_with_reach() {
        let h = over_walls_height(0.002, 0.065, 0.135, 0.003);
        assert!((h - (0.002 + 0.026 * 0.135 / 0.065)).abs() < 1e-12, "{h}");
        assert!((over_walls_height(0.002, 0.1, 0.05, 0.003) - 0.028).abs() < 1e-12);
    }

    #[test]
    fn angles() {
        let a = angle_between(Vector2::x(), Vector2::y());
        assert!((a - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((turned(Vector2::x(), a) - Vector2::y()).norm() < 1e-12);
    }
}
