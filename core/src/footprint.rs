//! Fixture footprints on the board: the area a fixture covers, seen from above.
//!
//! A START, SLOT or CONNECTOR covers an oriented rectangle, a PIVOT the disk of
//! its cap (the widest part of the peg). Shapes come from [`crate::spec`] and are
//! placed by the fixture's pose in B. Task validation uses them to check that a
//! fixture sits wholly on the board and that no two fixtures overlap; overlap is a
//! separating-axis test for two rectangles and a closest-point test where a disk
//! is involved.

use nalgebra::{Point2, Rotation2, Vector2};

use crate::spec;
use crate::task::{FixtureType, Pose2D};

/// The area one fixture covers on the board, in B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Footprint {
    /// An oriented rectangle.
    Rect {
        /// Centre in B, m.
        center_in_board: Point2<f64>,
        /// Half extents along the rectangle's own x and y, m.
        half_extents_m: Vector2<f64>,
        /// Rotation of the rectangle's x axis from B's x, rad.
        yaw_rad: f64,
    },
    /// A disk.
    Disk {
        /// Centre in B, m.
        center_in_board: Point2<f64>,
        /// Radius, m.
        radius_m: f64,
    },
}

/// An axis-aligned box in B: the extent of a footprint along B's axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    /// Smallest x and y covered, m.
    pub min_in_board: Point2<f64>,
    /// Largest x and y covered, m.
    pub max_in_board: Point2<f64>,
}

/// Pairs closer than this (m) of mutual penetration count as touching, not
/// overlapping, so fixtures placed edge to edge are allowed.
const TOUCH_TOLERANCE_M: f64 = 1e-9;

impl Footprint {
    /// The footprint of a fixture of `kind` at `pose` (the spec's shapes, turned
    /// by the pose's yaw).
    pub fn of(kind: FixtureType, pose: &Pose2D) -> Footprint {
        let center_in_board = Point2::new(pose.x, pose.y);
        let rect = |half_x: f64, half_y: f64| Footprint::Rect {
            center_in_board,
            half_extents_m: Vector2::new(half_x, half_y),
            yaw_rad: pose.yaw,
        };
        match kind {
            FixtureType::Start => rect(
                spec::start::HALF_EXTENTS_M[0],
                spec::start::HALF_EXTENTS_M[1],
            ),
            FixtureType::Pivot => Footprint::Disk {
                center_in_board,
                radius_m: spec::pivot::CAP_RADIUS_M,
            },
            FixtureType::Slot => rect(spec::slot::HALF_LENGTH_M, spec::slot::WALL_OUTER_Y_M),
            FixtureType::Connector => rect(
                spec::connector::HALF_EXTENTS_M[0],
                spec::connector::HALF_EXTENTS_M[1],
            ),
        }
    }

    /// The footprint's corners in B (a rectangle's four, counter-clockwise); a
    /// disk has none.
    pub fn corners_in_board(&self) -> Vec<Point2<f64>> {
        match *self {
            Footprint::Rect {
                center_in_board,
                half_extents_m,
                yaw_rad,
            } => {
                let board_from_rect = Rotation2::new(yaw_rad);
                [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
                    .into_iter()
                    .map(|(sx, sy)| {
                        center_in_board
                            + board_from_rect
                                * Vector2::new(sx * half_extents_m.x, sy * half_extents_m.y)
                    })
                    .collect()
            }
            Footprint::Disk { .. } => Vec::new(),
        }
    }

    /// The smallest axis-aligned box in B that holds the footprint.
    pub fn extent(&self) -> Extent {
        match *self {
            Footprint::Rect { .. } => {
                let corners = self.corners_in_board();
                let mut min_in_board = Point2::new(f64::INFINITY, f64::INFINITY);
                let mut max_in_board = Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
                for c in corners {
                    min_in_board = min_in_board.inf(&c);
                    max_in_board = max_in_board.sup(&c);
                }
                Extent {
                    min_in_board,
                    max_in_board,
                }
            }
            Footprint::Disk {
                center_in_board,
                radius_m,
            } => {
                let r = Vector2::new(radius_m, radius_m);
                Extent {
                    min_in_board: center_in_board - r,
                    max_in_board: center_in_board + r,
                }
            }
        }
    }

    /// Whether the two footprints share area (touching edges do not count).
    pub fn overlaps(&self, other: &Footprint) -> bool {
        match (*self, *other) {
            (
                Footprint::Disk {
                    center_in_board: a,
                    radius_m: ra,
                },
                Footprint::Disk {
                    center_in_board: b,
                    radius_m: rb,
                },
            ) => (a - b).norm() < ra + rb - TOUCH_TOLERANCE_M,
            (
                rect @ Footprint::Rect { .. },
                Footprint::Disk {
                    center_in_board,
                    radius_m,
                },
            )
            | (
                Footprint::Disk {
                    center_in_board,
                    radius_m,
                },
                rect @ Footprint::Rect { .. },
            ) => rect.distance_to_point(&center_in_board) < radius_m - TOUCH_TOLERANCE_M,
            (Footprint::Rect { .. }, Footprint::Rect { .. }) => rects_overlap(self, other),
        }
    }

    /// Distance from `point_in_board` to the footprint (0 inside it).
    pub fn distance_to_point(&self, point_in_board: &Point2<f64>) -> f64 {
        match *self {
            Footprint::Rect {
                center_in_board,
                half_extents_m,
                yaw_rad,
            } => {
                let rect_from_board = Rotation2::new(-yaw_rad);
                let p = rect_from_board * (point_in_board - center_in_board);
                let outside = Vector2::new(
                    (p.x.abs() - half_extents_m.x).max(0.0),
                    (p.y.abs() - half_extents_m.y).max(0.0),
                );
                outside.norm()
            }
            Footprint::Disk {
                center_in_board,
                radius_m,
            } => ((point_in_board - center_in_board).norm() - radius_m).max(0.0),
        }
    }
}

/// Separating-axis test for two oriented rectangles: they are disjoint exactly
/// when their projections onto one of the four edge normals do not overlap.
fn rects_overlap(a: &Footprint, b: &Footprint) -> bool {
    let corners_a = a.corners_in_board();
    let corners_b = b.corners_in_board();
    let axes = edge_normals(a).into_iter().chain(edge_normals(b));
    for axis in axes {
        let (min_a, max_a) = project(&corners_a, &axis);
        let (min_b, max_b) = project(&corners_b, &axis);
        let penetration = max_a.min(max_b) - min_a.max(min_b);
        if penetration <= TOUCH_TOLERANCE_M {
            return false;
        }
    }
    true
}

/// The unit normals of a rectangle's edges (its own x and y axes, in B).
fn edge_normals(footprint: &Footprint) -> Vec<Vector2<f64>> {
    match *footprint {
        Footprint::Rect { yaw_rad, .. } => {
            let (s, c) = yaw_rad.sin_cos();
            vec![Vector2::new(c, s), Vector2::new(-s, c)]
        }
        Footprint::Disk { .. } => Vec::new(),
    }
}

/// The interval the points cover along `axis`.
fn project(points: &[Point2<f64>], axis: &Vector2<f64>) -> (f64, f64) {
    points
        .iter()
        .map(|p| p.coords.dot(axis))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_4;

    fn pose(x: f64, y: f64, yaw: f64) -> Pose2D {
        Pose2D { x, y, yaw }
    }

    #[test]
    fn turned_rectangle_extent_grows() {
        let fp = Footprint::of(FixtureType::Slot, &pose(0.3, 0.2, FRAC_PI_4));
        let e = fp.extent();
        // Half diagonal projected on x: (0.025 + 0.012) / sqrt(2).
        let half = (0.025 + 0.012) / 2f64.sqrt();
        assert!((e.max_in_board.x - 0.3 - half).abs() < 1e-12);
        assert!((0.2 - e.min_in_board.y - half).abs() < 1e-12);
    }

    #[test]
    fn rectangles_separated_only_by_a_turned_axis_do_not_overlap() {
        // Two slots turned by 45 degrees, side by side along their common normal:
        // their axis-aligned boxes overlap but the rectangles do not.
        let n = Vector2::new(-FRAC_PI_4.sin(), FRAC_PI_4.cos());
        let a = Footprint::of(FixtureType::Slot, &pose(0.3, 0.2, FRAC_PI_4));
        let off = n * 0.025;
        let b = Footprint::of(
            FixtureType::Slot,
            &pose(0.3 + off.x, 0.2 + off.y, FRAC_PI_4),
        );
        let (ea, eb) = (a.extent(), b.extent());
        assert!(ea.max_in_board.x > eb.min_in_board.x, "boxes overlap");
        assert!(!a.overlaps(&b), "0.025 apart across walls 0.024 wide");
        let closer = n * 0.023;
        let c = Footprint::of(
            FixtureType::Slot,
            &pose(0.3 + closer.x, 0.2 + closer.y, FRAC_PI_4),
        );
        assert!(a.overlaps(&c));
    }

    #[test]
    fn edge_to_edge_is_touching_not_overlapping() {
        let a = Footprint::of(FixtureType::Connector, &pose(0.1, 0.1, 0.0));
        let b = Footprint::of(FixtureType::Connector, &pose(0.13, 0.1, 0.0));
        assert!(!a.overlaps(&b));
    }

    #[test]
    fn disk_against_rectangle_corner() {
        let rect = Footprint::of(FixtureType::Start, &pose(0.1, 0.1, 0.0));
        // Corner at (0.12, 0.115); a cap 0.012 in radius centred 0.010 away
        // diagonally overlaps, one 0.013 away does not.
        let d = 0.010 / 2f64.sqrt();
        let near = Footprint::of(FixtureType::Pivot, &pose(0.12 + d, 0.115 + d, 0.0));
        assert!(rect.overlaps(&near) && near.overlaps(&rect));
        let d = 0.013 / 2f64.sqrt();
        let far = Footprint::of(FixtureType::Pivot, &pose(0.12 + d, 0.115 + d, 0.0));
        assert!(!rect.overlaps(&far));
    }

    #[test]
    fn disks_overlap_by_distance() {
        let a = Footprint::of(FixtureType::Pivot, &pose(0.1, 0.1, 0.0));
        let b = Footprint::of(FixtureType::Pivot, &pose(0.123, 0.1, 0.0));
        let c = Footprint::of(FixtureType::Pivot, &pose(0.125, 0.1, 0.0));
        assert!(a.overlaps(&b));
        assert!(!a.overlaps(&c));
    }
}
