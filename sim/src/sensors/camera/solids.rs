//! The scene as coloured convex solids in B, with closed-form ray casts for
//! capsules and cylinders.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::{Capsule, ConvexPolyhedron, Cuboid, Cylinder, Shape};

use cablebt_core::FixtureType;
use cablebt_core::frames::board_from_fixture;
use cablebt_core::spec;

use super::CameraScene;
use crate::snapshot::{PlacedFixture, Scenario};

/// Which physical part a solid (and a pixel that sees it) belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The board's top plate.
    Board,
    /// A fixture, by its index in the route.
    Fixture(usize),
    /// The cable's tube.
    Cable,
    /// The plug's metal shell.
    PlugShell,
    /// The plug's overmould.
    PlugOvermould,
    /// Fingers and gripper body.
    Gripper,
    /// The arm's wrist and links.
    Arm,
}

/// A convex primitive the ray caster knows.
#[derive(Debug, Clone)]
pub enum Primitive {
    /// A box, centred on its frame.
    Cuboid(Cuboid),
    /// A cylinder along its frame's y axis (parry's convention).
    Cylinder(Cylinder),
    /// A capsule between two points of its frame.
    Capsule(Capsule),
    /// A convex hull.
    Convex(ConvexPolyhedron),
}

impl Primitive {
    pub(super) fn shape(&self) -> &dyn Shape {
        match self {
            Self::Cuboid(s) => s,
            Self::Cylinder(s) => s,
            Self::Capsule(s) => s,
            Self::Convex(s) => s,
        }
    }

    pub(super) fn cast_local(&self, ray: &Ray, max_toi: f64) -> Option<f64> {
        match self {
            Self::Cuboid(s) => s.cast_local_ray(ray, max_toi, true),
            Self::Cylinder(s) => cylinder_ray(s, ray).filter(|t| *t <= max_toi),
            Self::Capsule(s) => capsule_ray(s, ray).filter(|t| *t <= max_toi),
            Self::Convex(s) => s.cast_local_ray(ray, max_toi, true),
        }
    }

    /// Whether the point, in the primitive's own frame, lies inside it.
    pub fn contains_local_point(&self, point: &Point3<f64>) -> bool {
        self.shape().contains_local_point(point)
    }
}

/// First hit of a ray (from outside) on a capsule, in units of the ray's
/// direction, solved in closed form (parry's general convex cast is an
/// iterative GJK, many times slower for the thousand capsules of a cable).
pub(super) fn capsule_ray(capsule: &Capsule, ray: &Ray) -> Option<f64> {
    let scale = ray.dir.norm();
    if scale == 0.0 {
        return None;
    }
    let rd = ray.dir / scale;
    let (pa, pb, r) = (capsule.segment.a, capsule.segment.b, capsule.radius);
    let ba = pb - pa;
    let oa = ray.origin - pa;
    let baba = ba.dot(&ba);
    let bard = ba.dot(&rd);
    let baoa = ba.dot(&oa);
    let a = baba - bard * bard;
    if a > 1e-12 * baba.max(1e-12) {
        let b = baba * rd.dot(&oa) - baoa * bard;
        let c = baba * oa.dot(&oa) - baoa * baoa - r * r * baba;
        let h = b * b - a * c;
        if h < 0.0 {
            return None;
        }
        let t = (-b - h.sqrt()) / a;
        let y = baoa + t * bard;
        if y > 0.0 && y < baba {
            return (t >= 0.0).then_some(t / scale);
        }
    }
    // The caps: the nearer sphere hit of the two ends.
    [pa, pb]
        .iter()
        .filter_map(|end| {
            let oc = ray.origin - end;
            let b = rd.dot(&oc);
            let h = b * b - (oc.dot(&oc) - r * r);
            (h >= 0.0).then(|| -b - h.sqrt()).filter(|t| *t >= 0.0)
        })
        .fold(None, |best: Option<f64>, t| {
            Some(best.map_or(t, |b| b.min(t)))
        })
        .map(|t| t / scale)
}

/// First hit of a ray on a cylinder (parry's: axis along y, solid), in units of
/// the ray's direction, in closed form: 0 from inside, else the nearer of the
/// side and cap entries (parry's cast is an iterative GJK).
pub(super) fn cylinder_ray(cylinder: &Cylinder, ray: &Ray) -> Option<f64> {
    let (o, d) = (ray.origin, ray.dir);
    let (r, hh) = (cylinder.radius, cylinder.half_height);
    if o.x * o.x + o.z * o.z <= r * r && o.y.abs() <= hh {
        return Some(0.0);
    }
    let mut best: Option<f64> = None;
    let mut keep = |t: f64| {
        if t >= 0.0 && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    };
    // The side: (ox + t dx)^2 + (oz + t dz)^2 = r^2, entering, within the caps.
    let a = d.x * d.x + d.z * d.z;
    if a > 0.0 {
        let b = o.x * d.x + o.z * d.z;
        let c = o.x * o.x + o.z * o.z - r * r;
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let t = (-b - disc.sqrt()) / a;
            if (o.y + t * d.y).abs() <= hh {
                keep(t);
            }
        }
    }
    // The caps.
    if d.y != 0.0 {
        for y in [-hh, hh] {
            let t = (y - o.y) / d.y;
            let (x, z) = (o.x + t * d.x, o.z + t * d.z);
            if x * x + z * z <= r * r {
                keep(t);
            }
        }
    }
    best
}

/// One coloured convex solid of the scene, in B.
#[derive(Debug, Clone)]
pub struct Solid {
    /// Its shape, in its own frame.
    pub shape: Primitive,
    /// Its frame in B.
    pub board_from_solid: Isometry3<f64>,
    /// sRGB colour.
    pub colour: [u8; 3],
    /// What it belongs to.
    pub part: Part,
}

impl Solid {
    fn new(
        shape: Primitive,
        board_from_solid: Isometry3<f64>,
        colour: [u8; 3],
        part: Part,
    ) -> Self {
        Self {
            shape,
            board_from_solid,
            colour,
            part,
        }
    }

    /// A box with the given half extents centred at `centre` of frame `board_from_frame`.
    fn cuboid(
        board_from_frame: &Isometry3<f64>,
        centre: [f64; 3],
        half_extents: [f64; 3],
        colour: [u8; 3],
        part: Part,
    ) -> Self {
        let [x, y, z] = centre;
        let [hx, hy, hz] = half_extents;
        Self::new(
            Primitive::Cuboid(Cuboid::new(Vector3::new(hx, hy, hz))),
            board_from_frame * Isometry3::translation(x, y, z),
            colour,
            part,
        )
    }

    /// An upright cylinder (axis along the frame's z) from `z0` to `z1`.
    fn upright_cylinder(
        board_from_frame: &Isometry3<f64>,
        radius_m: f64,
        z0: f64,
        z1: f64,
        colour: [u8; 3],
        part: Part,
    ) -> Self {
        let turn_y_to_z =
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        let frame =
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.5 * (z0 + z1)), turn_y_to_z);
        Self::new(
            Primitive::Cylinder(Cylinder::new(0.5 * (z1 - z0), radius_m)),
            board_from_frame * frame,
            colour,
            part,
        )
    }

    /// A capsule between two points of B.
    fn capsule(a: Point3<f64>, b: Point3<f64>, radius_m: f64, colour: [u8; 3], part: Part) -> Self {
        Self::new(
            Primitive::Capsule(Capsule::new(a, b, radius_m)),
            Isometry3::identity(),
            colour,
            part,
        )
    }

    /// Distance from a point of B to the solid, m (0 inside it).
    pub fn distance_to_point_in_board(&self, point_in_board: &Point3<f64>) -> f64 {
        let local = self
            .board_from_solid
            .inverse_transform_point(point_in_board);
        self.shape.shape().distance_to_local_point(&local, true)
    }

    /// Whether a point of B lies inside the solid.
    pub fn contains_point_in_board(&self, point_in_board: &Point3<f64>) -> bool {
        let local = self
            .board_from_solid
            .inverse_transform_point(point_in_board);
        self.shape.contains_local_point(&local)
    }
}

/// The board's top plate.
pub fn board_solid() -> Solid {
    let (sx, sy, t) = (
        spec::board::SIZE_X_M,
        spec::board::SIZE_Y_M,
        spec::board::THICKNESS_M,
    );
    Solid::cuboid(
        &Isometry3::identity(),
        [0.5 * sx, 0.5 * sy, -0.5 * t],
        [0.5 * sx, 0.5 * sy, 0.5 * t],
        spec::board::COLOUR,
        Part::Board,
    )
}

/// The solids of one fixture at its actual pose, per the spec's shapes.
///
/// START is a plain box (the clamped end of the cable is inside it). PIVOT is a
/// shaft and a cap. SLOT is two walls whose inner top edges carry the chamfer
/// (each wall a convex prism) and the channel floor between them. CONNECTOR is
/// a housing with the receptacle left open: four walls round the opening and a
/// block under it (the USB tongue inside a real socket is left out).
pub fn fixture_solids(fixture: &PlacedFixture, index: usize) -> Vec<Solid> {
    let frame = board_from_fixture(&fixture.actual_pose);
    let part = Part::Fixture(index);
    match fixture.kind {
        FixtureType::Start => {
            let [hx, hy, hz] = spec::start::HALF_EXTENTS_M;
            vec![Solid::cuboid(
                &frame,
                [0.0, 0.0, hz],
                [hx, hy, hz],
                spec::start::COLOUR,
                part,
            )]
        }
        FixtureType::Pivot => {
            use spec::pivot::*;
            vec![
                Solid::upright_cylinder(&frame, SHAFT_RADIUS_M, 0.0, SHAFT_HEIGHT_M, COLOUR, part),
                Solid::upright_cylinder(
                    &frame,
                    CAP_RADIUS_M,
                    SHAFT_HEIGHT_M,
                    CAP_TOP_M,
                    COLOUR,
                    part,
                ),
            ]
        }
        FixtureType::Slot => {
            use spec::slot::*;
            let mut solids = Vec::with_capacity(3);
            for side in [1.0, -1.0] {
                let chamfer_y = 0.5 * CHAMFER_TOP_WIDTH_M;
                let section = [
                    (WALL_INNER_Y_M, 0.0),
                    (WALL_OUTER_Y_M, 0.0),
                    (WALL_OUTER_Y_M, WALL_HEIGHT_M),
                    (chamfer_y, WALL_HEIGHT_M),
                    (WALL_INNER_Y_M, WALL_HEIGHT_M - CHAMFER_DEPTH_M),
                ];
                let points: Vec<Point3<f64>> = [-HALF_LENGTH_M, HALF_LENGTH_M]
                    .iter()
                    .flat_map(|&x| {
                        section
                            .iter()
                            .map(move |&(y, z)| Point3::new(x, side * y, z))
                    })
                    .collect();
                if let Some(hull) = ConvexPolyhedron::from_convex_hull(&points) {
                    solids.push(Solid::new(Primitive::Convex(hull), frame, COLOUR, part));
                }
            }
            solids.push(Solid::cuboid(
                &frame,
                [0.0, 0.0, 0.5 * FLOOR_Z_M],
                [HALF_LENGTH_M, WALL_INNER_Y_M, 0.5 * FLOOR_Z_M],
                COLOUR,
                part,
            ));
            solids
        }
        FixtureType::Connector => {
            use spec::connector::*;
            let [hx, hy] = HALF_EXTENTS_M;
            let (rx, ry) = (0.5 * RECEPTACLE_X_M, 0.5 * RECEPTACLE_Y_M);
            let floor = HEIGHT_M - RECEPTACLE_DEPTH_M;
            let hz = 0.5 * HEIGHT_M;
            let end_wall = 0.5 * (hx - rx);
            let side_wall = 0.5 * (hy - ry);
            vec![
                Solid::cuboid(
                    &frame,
                    [-(rx + end_wall), 0.0, hz],
                    [end_wall, hy, hz],
                    COLOUR,
                    part,
                ),
                Solid::cuboid(
                    &frame,
                    [rx + end_wall, 0.0, hz],
                    [end_wall, hy, hz],
                    COLOUR,
                    part,
                ),
                Solid::cuboid(
                    &frame,
                    [0.0, -(ry + side_wall), hz],
                    [rx, side_wall, hz],
                    COLOUR,
                    part,
                ),
                Solid::cuboid(
                    &frame,
                    [0.0, ry + side_wall, hz],
                    [rx, side_wall, hz],
                    COLOUR,
                    part,
                ),
                Solid::cuboid(
                    &frame,
                    [0.0, 0.0, 0.5 * floor],
                    [rx, ry, 0.5 * floor],
                    COLOUR,
                    part,
                ),
            ]
        }
    }
}

/// The board and every fixture of the scenario at its actual pose.
pub fn static_solids(scenario: &Scenario) -> Vec<Solid> {
    let mut solids = vec![board_solid()];
    for (index, fixture) in scenario.fixtures.iter().enumerate() {
        solids.extend(fixture_solids(fixture, index));
    }
    solids
}

/// The cable's tube: one capsule a centreline segment.
pub fn cable_solids(centreline_in_board_m: &[Point3<f64>]) -> Vec<Solid> {
    let radius = 0.5 * spec::cable::DIAMETER_M;
    centreline_in_board_m
        .windows(2)
        .filter(|w| (w[1] - w[0]).norm() > 1e-9)
        .map(|w| Solid::capsule(w[0], w[1], radius, spec::cable::COLOUR, Part::Cable))
        .collect()
}

/// The plug's shell and overmould, given the shell frame in B (origin at the
/// tip face's centre, z out of the tip).
pub fn plug_solids(plug_shell_in_board: &Isometry3<f64>) -> Vec<Solid> {
    let [sx, sy, sl] = spec::plug::SHELL_SIZE_M;
    let [ox, oy, ol] = spec::plug::OVERMOULD_SIZE_M;
    vec![
        Solid::cuboid(
            plug_shell_in_board,
            [0.0, 0.0, -0.5 * sl],
            [0.5 * sx, 0.5 * sy, 0.5 * sl],
            spec::plug::SHELL_COLOUR,
            Part::PlugShell,
        ),
        Solid::cuboid(
            plug_shell_in_board,
            [0.0, 0.0, -sl - 0.5 * ol],
            [0.5 * ox, 0.5 * oy, 0.5 * ol],
            spec::plug::OVERMOULD_COLOUR,
            Part::PlugOvermould,
        ),
    ]
}

/// Fingers, gripper body, wrist and two arm links, given the TCP frame in B.
pub fn gripper_solids(tcp_in_board: &Isometry3<f64>, gripper_width_m: f64) -> Vec<Solid> {
    use spec::gripper_geometry::*;
    let [fx, fy, fz] = FINGER_SIZE_M;
    let [bx, by, bz] = BODY_SIZE_M;
    let half_width =
        0.5 * gripper_width_m.clamp(spec::gripper::MIN_WIDTH_M, spec::gripper::MAX_WIDTH_M);
    let finger_y = half_width + 0.5 * fy;
    let body_z = -fz - 0.5 * bz;
    let wrist_bottom = -fz - bz;
    let wrist_top = wrist_bottom - WRIST_LENGTH_M;
    let wrist_top_in_board = tcp_in_board * Point3::new(0.0, 0.0, wrist_top);
    let shoulder = Point3::from(SHOULDER_IN_BOARD_M);
    let elbow =
        nalgebra::center(&wrist_top_in_board, &shoulder) + Vector3::new(0.0, 0.0, ELBOW_RISE_M);
    vec![
        Solid::cuboid(
            tcp_in_board,
            [0.0, finger_y, -0.5 * fz],
            [0.5 * fx, 0.5 * fy, 0.5 * fz],
            GRIPPER_COLOUR,
            Part::Gripper,
        ),
        Solid::cuboid(
            tcp_in_board,
            [0.0, -finger_y, -0.5 * fz],
            [0.5 * fx, 0.5 * fy, 0.5 * fz],
            GRIPPER_COLOUR,
            Part::Gripper,
        ),
        Solid::cuboid(
            tcp_in_board,
            [0.0, 0.0, body_z],
            [0.5 * bx, 0.5 * by, 0.5 * bz],
            GRIPPER_COLOUR,
            Part::Gripper,
        ),
        Solid::upright_cylinder(
            tcp_in_board,
            WRIST_RADIUS_M,
            wrist_top,
            wrist_bottom,
            ARM_COLOUR,
            Part::Arm,
        ),
        Solid::capsule(
            wrist_top_in_board,
            elbow,
            LINK_RADIUS_M,
            ARM_COLOUR,
            Part::Arm,
        ),
        Solid::capsule(elbow, shoulder, LINK_RADIUS_M, ARM_COLOUR, Part::Arm),
    ]
}

/// The moving solids of a camera scene: cable, plug, gripper and arm.
pub fn dynamic_solids(scene: &CameraScene) -> Vec<Solid> {
    let mut solids = Vec::new();
    if let Some(centreline) = &scene.cable_centreline_in_board_m {
        solids.extend(cable_solids(centreline));
    }
    if let Some(shell) = &scene.plug_shell_in_board {
        solids.extend(plug_solids(shell));
    }
    if let Some(tcp) = &scene.tcp_in_board {
        solids.extend(gripper_solids(tcp, scene.gripper_width_m));
    }
    solids
}
