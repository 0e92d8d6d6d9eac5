//! The static world: the board, the table under it and every fixture's real
//! shape as parry3d convex shapes, with precomputed bounding boxes.
//!
//! Shapes in a fixture's frame F (spec "Fixtures"):
//! - START: one box.
//! - PIVOT: the shaft and the cap, two cylinders.
//! - SLOT: the channel floor (a box) and two walls, each a convex prism whose
//!   cross-section carries the chamfer (the top 3 mm of the channel widen from
//!   4.6 mm to 10 mm).
//! - CONNECTOR: the housing as five boxes around the receptacle (two end walls,
//!   two side walls, the floor under the 12 mm deep opening) and the contact
//!   tongue filling the opening's -y side up to 1 mm below the top face.
//!
//! The board is a 12 mm plate whose top is z = 0 over the board's footprint;
//! beyond its edges the cable falls to the table, a wide slab at the plate's
//! underside.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::shape::{ConvexPolyhedron, Cuboid, Cylinder, SharedShape};

use cablebt_core::FixtureType;
use cablebt_core::frames::board_from_fixture;
use cablebt_core::spec;

use crate::snapshot::PlacedFixture;

/// What a static shape belongs to (decides the friction coefficient).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Owner {
    /// The board's plate.
    Board,
    /// The table under the board.
    Table,
    /// A fixture, by index in the scenario's fixtures.
    Fixture(usize),
}

/// One static convex shape.
#[derive(Clone)]
pub struct StaticShape {
    /// The shape, in its own frame.
    pub shape: SharedShape,
    /// Its frame in B.
    pub pose: Isometry3<f64>,
    /// Its bounding box in B (the table's is clipped to a large box).
    pub aabb: Aabb,
    /// What it belongs to.
    pub owner: Owner,
    /// Whether it is the START clamp's box (the cable's first segment leaves it).
    pub is_clamp: bool,
    /// Whether it is a connector's contact tongue (the plug's open shell half
    /// takes it; only the contact carrier meets it).
    pub is_tongue: bool,
}

/// What a fixture's shape is beyond its geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// A plain solid.
    Solid,
    /// The START clamp's box.
    Clamp,
    /// A connector's contact tongue.
    Tongue,
}

impl std::fmt::Debug for StaticShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StaticShape")
            .field("owner", &self.owner)
            .field("aabb", &self.aabb)
            .finish_non_exhaustive()
    }
}

/// A fixture's shapes and their joint bounding box.
#[derive(Debug, Clone)]
pub struct FixtureShapes {
    /// Index range into [`Statics::shapes`].
    pub shapes: std::ops::Range<usize>,
    /// Union of the shapes' boxes.
    pub aabb: Aabb,
}

/// Every static shape of the cell.
#[derive(Debug, Clone)]
pub struct Statics {
    /// All shapes: board, table, then each fixture's.
    pub shapes: Vec<StaticShape>,
    /// Per fixture, its shapes.
    pub fixtures: Vec<FixtureShapes>,
    /// Index of the board's plate.
    pub board: usize,
    /// Index of the table.
    pub table: usize,
}

fn cuboid_in(
    frame: &Isometry3<f64>,
    centre: [f64; 3],
    half: [f64; 3],
) -> (SharedShape, Isometry3<f64>) {
    let pose = frame * Translation3::new(centre[0], centre[1], centre[2]);
    (SharedShape::new(Cuboid::new(Vector3::from(half))), pose)
}

/// A cylinder standing upright (axis along z) from `z0` to `z1` in `frame`.
fn upright_cylinder(
    frame: &Isometry3<f64>,
    radius: f64,
    z0: f64,
    z1: f64,
) -> (SharedShape, Isometry3<f64>) {
    // parry's cylinders run along their local y: turn y onto z.
    let pose = frame
        * Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.5 * (z0 + z1)),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        );
    (
        SharedShape::new(Cylinder::new(0.5 * (z1 - z0), radius)),
        pose,
    )
}

/// One slot wall (side +1 or -1 in y) as a convex prism with the chamfer.
fn slot_wall(frame: &Isometry3<f64>, side: f64) -> Option<(SharedShape, Isometry3<f64>)> {
    use spec::slot::*;
    let inner = WALL_INNER_Y_M;
    let outer = WALL_OUTER_Y_M;
    let top = WALL_HEIGHT_M;
    let chamfer_y = 0.5 * CHAMFER_TOP_WIDTH_M;
    let chamfer_z = top - CHAMFER_DEPTH_M;
    let section = [
        (inner, 0.0),
        (outer, 0.0),
        (outer, top),
        (chamfer_y, top),
        (inner, chamfer_z),
    ];
    let mut points = Vec::with_capacity(10);
    for x in [-HALF_LENGTH_M, HALF_LENGTH_M] {
        for (y, z) in section {
            points.push(Point3::new(x, side * y, z));
        }
    }
    let hull = ConvexPolyhedron::from_convex_hull(&points)?;
    Some((SharedShape::new(hull), *frame))
}

/// The shapes of one fixture in B.
pub fn fixture_shapes(fixture: &PlacedFixture) -> Vec<(SharedShape, Isometry3<f64>, Role)> {
    let frame = board_from_fixture(&fixture.actual_pose);
    let mut out = Vec::new();
    match fixture.kind {
        FixtureType::Start => {
            let [hx, hy, hz] = spec::start::HALF_EXTENTS_M;
            let (s, p) = cuboid_in(&frame, [0.0, 0.0, hz], [hx, hy, hz]);
            out.push((s, p, Role::Clamp));
        }
        FixtureType::Pivot => {
            use spec::pivot::*;
            let (s, p) = upright_cylinder(&frame, SHAFT_RADIUS_M, 0.0, SHAFT_HEIGHT_M);
            out.push((s, p, Role::Solid));
            let (s, p) = upright_cylinder(&frame, CAP_RADIUS_M, SHAFT_HEIGHT_M, CAP_TOP_M);
            out.push((s, p, Role::Solid));
        }
        FixtureType::Slot => {
            use spec::slot::*;
            let hz = 0.5 * FLOOR_Z_M;
            let (s, p) = cuboid_in(&frame, [0.0, 0.0, hz], [HALF_LENGTH_M, WALL_INNER_Y_M, hz]);
            out.push((s, p, Role::Solid));
            for side in [1.0, -1.0] {
                if let Some((s, p)) = slot_wall(&frame, side) {
                    out.push((s, p, Role::Solid));
                }
            }
        }
        FixtureType::Connector => {
            use spec::connector::*;
            let [hx, hy] = HALF_EXTENTS_M;
            let (rx, ry) = (0.5 * RECEPTACLE_X_M, 0.5 * RECEPTACLE_Y_M);
            let floor = HEIGHT_M - RECEPTACLE_DEPTH_M;
            let hz = 0.5 * HEIGHT_M;
            let end_wall = 0.5 * (hx - rx);
            let side_wall = 0.5 * (hy - ry);
            let boxes = [
                ([-(rx + end_wall), 0.0, hz], [end_wall, hy, hz]),
                ([rx + end_wall, 0.0, hz], [end_wall, hy, hz]),
                ([0.0, -(ry + side_wall), hz], [rx, side_wall, hz]),
                ([0.0, ry + side_wall, hz], [rx, side_wall, hz]),
                ([0.0, 0.0, 0.5 * floor], [rx, ry, 0.5 * floor]),
            ];
            for (c, h) in boxes {
                let (s, p) = cuboid_in(&frame, c, h);
                out.push((s, p, Role::Solid));
            }
            // The contact tongue along the opening's -y wall, from the floor
            // up to just below the top face.
            let [tx, ty] = TONGUE_SECTION_M;
            let tongue_top = HEIGHT_M - TONGUE_TOP_BELOW_FACE_M;
            let (s, p) = cuboid_in(
                &frame,
                [0.0, -ry + 0.5 * ty, 0.5 * (floor + tongue_top)],
                [0.5 * tx, 0.5 * ty, 0.5 * (tongue_top - floor)],
            );
            out.push((s, p, Role::Tongue));
        }
    }
    out
}

impl Statics {
    /// The board, the table and `fixtures`.
    pub fn new(fixtures: &[PlacedFixture]) -> Statics {
        let mut shapes = Vec::new();
        let t = spec::board::THICKNESS_M;
        let (bx, by) = (spec::board::SIZE_X_M, spec::board::SIZE_Y_M);
        let board_pose = Isometry3::translation(0.5 * bx, 0.5 * by, -0.5 * t);
        let board_shape = SharedShape::new(Cuboid::new(Vector3::new(0.5 * bx, 0.5 * by, 0.5 * t)));
        shapes.push(StaticShape {
            aabb: board_shape.compute_aabb(&board_pose),
            shape: board_shape,
            pose: board_pose,
            owner: Owner::Board,
            is_clamp: false,
            is_tongue: false,
        });
        // The table: a 10 m slab under the plate.
        let table_pose = Isometry3::translation(0.0, 0.0, -t - 0.5);
        let table_shape = SharedShape::new(Cuboid::new(Vector3::new(5.0, 5.0, 0.5)));
        shapes.push(StaticShape {
            aabb: table_shape.compute_aabb(&table_pose),
            shape: table_shape,
            pose: table_pose,
            owner: Owner::Table,
            is_clamp: false,
            is_tongue: false,
        });
        let mut fixture_sets = Vec::with_capacity(fixtures.len());
        for (index, fixture) in fixtures.iter().enumerate() {
            let first = shapes.len();
            let mut aabb = Aabb::new_invalid();
            for (shape, pose, role) in fixture_shapes(fixture) {
                let b = shape.compute_aabb(&pose);
                aabb.merge(&b);
                shapes.push(StaticShape {
                    shape,
                    pose,
                    aabb: b,
                    owner: Owner::Fixture(index),
                    is_clamp: role == Role::Clamp,
                    is_tongue: role == Role::Tongue,
                });
            }
            fixture_sets.push(FixtureShapes {
                shapes: first..shapes.len(),
                aabb,
            });
        }
        Statics {
            shapes,
            fixtures: fixture_sets,
            board: 0,
            table: 1,
        }
    }

    /// Whether the xy point lies over the board's plate at least `inset` in from its edges.
    pub fn over_board(&self, x: f64, y: f64, inset: f64) -> bool {
        x >= inset
            && y >= inset
            && x <= spec::board::SIZE_X_M - inset
            && y <= spec::board::SIZE_Y_M - inset
    }
}
