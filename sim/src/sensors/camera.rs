//! The simulated Azure Kinect (NFOV): coloured point clouds of the board.
//!
//! One ray a pixel of a 640 x 576 pinhole is cast from the camera's TRUE pose
//! against the board, every fixture's spec shape at its actual pose, the cable
//! (a swept tube: one capsule a centreline segment), the plug's two boxes and the
//! gripper and arm where they are in view. The nearest hit of each ray wins
//! (occlusion); rays that hit nothing give no point. Then the sensor's artefacts:
//! flying pixels at depth edges (depth and colour mixed between the two sides),
//! 0.5 % outliers, depth noise sigma 1.5 mm along the ray and a little colour
//! noise. The cloud is in the true camera frame C, and it reports the CALIBRATED
//! camera pose (`Scenario::board_from_camera_calibrated`), as a real cell's
//! calibration would.
//!
//! Rays are not tested against every solid: each solid's bounding box is
//! projected into the image and only the pixels it covers are cast against it,
//! into a depth buffer. The static part (board and fixtures) is rendered once per
//! scenario by [`KinectModel::new`]; a capture copies it and adds the cable, plug
//! and gripper.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::{Capsule, ConvexPolyhedron, Cuboid, Cylinder, Shape};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use cablebt_core::FixtureType;
use cablebt_core::frames::board_from_fixture;
use cablebt_core::spec;
use cablebt_hw::PointCloud;

use crate::snapshot::{PlacedFixture, Scenario};

/// What moves in front of the camera, beside the static board and fixtures.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CameraScene {
    /// The cable's centreline from the clamp exit to the plug, in B, m; `None`
    /// leaves the cable out (the board without the cable).
    pub cable_centreline_in_board_m: Option<Vec<Point3<f64>>>,
    /// The plug's shell frame in B (see `WorldSnapshot::plug_shell_in_board`);
    /// `None` leaves the plug out.
    pub plug_shell_in_board: Option<Isometry3<f64>>,
    /// The TCP frame in B; `None` when the arm is parked out of view.
    pub tcp_in_board: Option<Isometry3<f64>>,
    /// Opening between the fingers, m.
    pub gripper_width_m: f64,
}

impl CameraScene {
    /// The scene of a [`crate::WorldSnapshot`]: its cable, plug and gripper.
    pub fn from_snapshot(snapshot: &crate::WorldSnapshot) -> Self {
        Self {
            cable_centreline_in_board_m: Some(snapshot.cable_centreline_in_board_m.clone()),
            plug_shell_in_board: Some(snapshot.plug_shell_in_board),
            tcp_in_board: Some(snapshot.tcp_in_board),
            gripper_width_m: snapshot.gripper_width_m,
        }
    }
}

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
    fn shape(&self) -> &dyn Shape {
        match self {
            Self::Cuboid(s) => s,
            Self::Cylinder(s) => s,
            Self::Capsule(s) => s,
            Self::Convex(s) => s,
        }
    }

    fn cast_local(&self, ray: &Ray, max_toi: f64) -> Option<f64> {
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
fn capsule_ray(capsule: &Capsule, ray: &Ray) -> Option<f64> {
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
fn cylinder_ray(cylinder: &Cylinder, ray: &Ray) -> Option<f64> {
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

/// How pixels map to rays in the viewer's frame V, whose z axis is the viewing
/// direction. Every ray has a direction with z = 1, so a hit's time of impact
/// is its depth along V's z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// A pinhole: rays from V's origin through pixel centres.
    Pinhole {
        /// Image width, px.
        width: u32,
        /// Image height, px.
        height: u32,
        /// Focal length, px (square pixels).
        focal_px: f64,
        /// Principal point, px from the left edge.
        cx: f64,
        /// Principal point, px from the top edge.
        cy: f64,
    },
    /// Parallel rays along V's z from the plane z = 0, pixel (i, j) at
    /// ((i + 0.5) s, (j + 0.5) s).
    Orthographic {
        /// Image width, px.
        width: u32,
        /// Image height, px.
        height: u32,
        /// Pixel size s, m.
        m_per_px: f64,
    },
}

impl Projection {
    /// The simulated Azure Kinect in NFOV unbinned mode.
    pub fn kinect_nfov() -> Self {
        let (w, h) = (spec::kinect::WIDTH_PX, spec::kinect::HEIGHT_PX);
        Self::Pinhole {
            width: w,
            height: h,
            focal_px: spec::kinect_model::FOCAL_LENGTH_PX,
            cx: 0.5 * f64::from(w),
            cy: 0.5 * f64::from(h),
        }
    }

    /// Image size, px.
    pub fn size(&self) -> (u32, u32) {
        match *self {
            Self::Pinhole { width, height, .. } | Self::Orthographic { width, height, .. } => {
                (width, height)
            }
        }
    }

    /// The ray of pixel (i, j) in V: origin and direction (z = 1).
    pub fn ray(&self, i: u32, j: u32) -> (Point3<f64>, Vector3<f64>) {
        let (u, v) = (f64::from(i) + 0.5, f64::from(j) + 0.5);
        match *self {
            Self::Pinhole {
                focal_px, cx, cy, ..
            } => (
                Point3::origin(),
                Vector3::new((u - cx) / focal_px, (v - cy) / focal_px, 1.0),
            ),
            Self::Orthographic { m_per_px, .. } => {
                (Point3::new(u * m_per_px, v * m_per_px, 0.0), Vector3::z())
            }
        }
    }

    /// Pixels whose centres may see a box given in V: (i0, i1, j0, j1), inclusive,
    /// or `None` when none can.
    fn pixel_rect(&self, aabb: &Aabb) -> Option<(u32, u32, u32, u32)> {
        let (width, height) = self.size();
        let (umin, umax, vmin, vmax) = match *self {
            Self::Pinhole {
                focal_px, cx, cy, ..
            } => {
                if aabb.maxs.z <= 1e-6 {
                    return None;
                }
                if aabb.mins.z <= 1e-3 {
                    (
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                    )
                } else {
                    let zs = [aabb.mins.z, aabb.maxs.z];
                    let us = zs
                        .iter()
                        .flat_map(|z| [aabb.mins.x / z, aabb.maxs.x / z])
                        .map(|t| focal_px * t + cx);
                    let vs = zs
                        .iter()
                        .flat_map(|z| [aabb.mins.y / z, aabb.maxs.y / z])
                        .map(|t| focal_px * t + cy);
                    let (umin, umax) = min_max(us);
                    let (vmin, vmax) = min_max(vs);
                    (umin, umax, vmin, vmax)
                }
            }
            Self::Orthographic { m_per_px, .. } => {
                if aabb.maxs.z <= 0.0 {
                    return None;
                }
                (
                    aabb.mins.x / m_per_px,
                    aabb.maxs.x / m_per_px,
                    aabb.mins.y / m_per_px,
                    aabb.maxs.y / m_per_px,
                )
            }
        };
        let range = |lo: f64, hi: f64, n: u32| -> Option<(u32, u32)> {
            let first = (lo - 0.5).ceil().max(0.0);
            let last = (hi - 0.5).floor().min(f64::from(n) - 1.0);
            // Both are whole numbers inside [0, n - 1] here, so the casts are exact.
            (first <= last).then_some((first as u32, last as u32))
        };
        let (i0, i1) = range(umin, umax, width)?;
        let (j0, j1) = range(vmin, vmax, height)?;
        Some((i0, i1, j0, j1))
    }
}

fn min_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// A depth buffer: the nearest hit of each pixel's ray, noise free.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Depth along the viewer's z of each pixel, row-major, m; infinite where the
    /// ray hits nothing.
    pub depth_m: Vec<f64>,
    /// Colour of what each pixel sees.
    pub colour: Vec<[u8; 3]>,
    /// What each pixel sees (`None` for nothing).
    pub part: Vec<Option<Part>>,
}

impl DepthImage {
    /// An image that sees nothing.
    pub fn empty(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            depth_m: vec![f64::INFINITY; n],
            colour: vec![[0, 0, 0]; n],
            part: vec![None; n],
        }
    }

    /// Casts the pixels each solid may cover against it, keeping the nearest hit.
    /// `viewer_from_board` maps B into the viewer's frame.
    pub fn splat(
        &mut self,
        projection: &Projection,
        viewer_from_board: &Isometry3<f64>,
        solids: &[Solid],
    ) {
        for solid in solids {
            let viewer_from_solid = viewer_from_board * solid.board_from_solid;
            let aabb = solid.shape.shape().compute_aabb(&viewer_from_solid);
            let Some((i0, i1, j0, j1)) = projection.pixel_rect(&aabb) else {
                continue;
            };
            let solid_from_viewer = viewer_from_solid.inverse();
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let index = j as usize * self.width as usize + i as usize;
                    let (origin, dir) = projection.ray(i, j);
                    let local = Ray::new(solid_from_viewer * origin, solid_from_viewer * dir);
                    let best = self.depth_m[index].min(spec::kinect_model::MAX_RANGE_M * 2.0);
                    if let Some(toi) = solid.shape.cast_local(&local, best)
                        && toi < self.depth_m[index]
                    {
                        self.depth_m[index] = toi;
                        self.colour[index] = solid.colour;
                        self.part[index] = Some(solid.part);
                    }
                }
            }
        }
    }
}

/// The simulated Kinect of one scenario, with the static scene rendered once.
#[derive(Debug, Clone)]
pub struct KinectModel {
    projection: Projection,
    camera_from_board_true: Isometry3<f64>,
    board_from_camera_calibrated: Isometry3<f64>,
    static_image: DepthImage,
}

impl KinectModel {
    /// Renders the board and fixtures of `scenario` from the camera's true pose.
    pub fn new(scenario: &Scenario) -> Self {
        let projection = Projection::kinect_nfov();
        let (w, h) = projection.size();
        let camera_from_board_true = scenario.board_from_camera_true.inverse();
        let mut static_image = DepthImage::empty(w, h);
        static_image.splat(
            &projection,
            &camera_from_board_true,
            &static_solids(scenario),
        );
        Self {
            projection,
            camera_from_board_true,
            board_from_camera_calibrated: scenario.board_from_camera_calibrated,
            static_image,
        }
    }

    /// The noise-free depth image of the scene (static part plus `scene`).
    pub fn render_depth(&self, scene: &CameraScene) -> DepthImage {
        let mut image = self.static_image.clone();
        image.splat(
            &self.projection,
            &self.camera_from_board_true,
            &dynamic_solids(scene),
        );
        image
    }

    /// One coloured point cloud of the scene with the sensor's artefacts. The
    /// cloud's `stamp_s` is 0; the caller that knows the time sets it.
    pub fn capture(&self, scene: &CameraScene, rng: &mut rand_pcg::Pcg64) -> PointCloud {
        let image = self.render_depth(scene);
        let points = sensor_points(&self.projection, &image, rng);
        let (points_in_camera_m, colours) = points.into_iter().unzip();
        PointCloud {
            stamp_s: 0.0,
            points_in_camera_m,
            colours,
            board_from_camera: self.board_from_camera_calibrated,
        }
    }
}

/// Turns a noise-free depth image into the points a Kinect would report.
fn sensor_points(
    projection: &Projection,
    image: &DepthImage,
    rng: &mut rand_pcg::Pcg64,
) -> Vec<(Point3<f32>, [u8; 3])> {
    use spec::kinect::{DEPTH_NOISE_SIGMA_M, OUTLIER_FRACTION};
    use spec::kinect_model::*;
    let (w, h) = (image.width as usize, image.height as usize);
    let mut out = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let index = j * w + i;
            let mut depth = image.depth_m[index];
            if !depth.is_finite() {
                continue;
            }
            let mut colour = image.colour[index].map(f64::from);
            // The neighbour across the largest depth step, if it is an edge.
            let neighbours = [
                (i > 0).then(|| index - 1),
                (i + 1 < w).then(|| index + 1),
                (j > 0).then(|| index - w),
                (j + 1 < h).then(|| index + w),
            ];
            let edge = neighbours
                .into_iter()
                .flatten()
                .filter(|&n| image.depth_m[n].is_finite())
                .map(|n| (n, (image.depth_m[n] - depth).abs()))
                .filter(|&(_, step)| step > FLYING_PIXEL_EDGE_M)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((n, _)) = edge
                && rng.random::<f64>() < FLYING_PIXEL_PROBABILITY
            {
                let t: f64 = rng.random();
                depth += t * (image.depth_m[n] - depth);
                let other = image.colour[n].map(f64::from);
                colour = [0, 1, 2].map(|c| colour[c] + t * (other[c] - colour[c]));
            }
            // Pixel coordinates are below 2^16, exact in u32.
            let (_, dir) = projection.ray(i as u32, j as u32);
            let mut range = depth * dir.norm();
            if rng.random::<f64>() < OUTLIER_FRACTION {
                let (lo, hi) = OUTLIER_RANGE_FACTOR;
                range *= rng.random_range(lo..hi);
            }
            let noise: f64 = StandardNormal.sample(rng);
            range += DEPTH_NOISE_SIGMA_M * noise;
            if !(MIN_RANGE_M..=MAX_RANGE_M).contains(&range) {
                continue;
            }
            let p = dir.normalize() * range;
            let rgb = colour.map(|c| {
                let n: f64 = StandardNormal.sample(rng);
                // Clamped into [0, 255] before the cast.
                (c + COLOUR_NOISE_SIGMA * n).round().clamp(0.0, 255.0) as u8
            });
            // Metres in f32: sub-micrometre resolution at these ranges.
            out.push((Point3::new(p.x as f32, p.y as f32, p.z as f32), rgb));
        }
    }
    out
}

/// Captures one coloured point cloud of `scene` in `scenario`: the simulated
/// Kinect's one-shot entry point (renders the static scene each call; keep a
/// [`KinectModel`] to capture repeatedly).
pub fn capture(scenario: &Scenario, scene: &CameraScene, rng: &mut rand_pcg::Pcg64) -> PointCloud {
    KinectModel::new(scenario).capture(scene, rng)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_cylinder_hits_agree_with_parry() {
        use rand::SeedableRng;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let cylinder = Cylinder::new(0.06, 0.035);
        let mut hits = 0;
        for _ in 0..20_000 {
            let origin = Point3::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
            );
            let target = Point3::new(
                rng.random_range(-0.05..0.05),
                rng.random_range(-0.08..0.08),
                rng.random_range(-0.05..0.05),
            );
            let ray = Ray::new(origin, (target - origin) * rng.random_range(0.5..2.0));
            if origin.x * origin.x + origin.z * origin.z <= 0.035 * 0.035 && origin.y.abs() <= 0.06
            {
                assert_eq!(cylinder_ray(&cylinder, &ray), Some(0.0));
                continue;
            }
            let ours = cylinder_ray(&cylinder, &ray);
            let theirs = cylinder.cast_local_ray(&ray, f64::MAX, true);
            let scale = ray.dir.norm();
            let rim_distance = |t: f64| {
                let p = ray.point_at(t);
                let side = ((p.x * p.x + p.z * p.z).sqrt() - 0.035).abs();
                let cap = (p.y.abs() - 0.06).abs();
                (side, cap)
            };
            if let Some(t) = ours {
                // On the surface: on the side within the caps, or on a cap.
                let p = ray.point_at(t);
                let (side, cap) = rim_distance(t);
                assert!(
                    (side < 1e-9 && p.y.abs() <= 0.06 + 1e-9)
                        || (cap < 1e-9 && (p.x * p.x + p.z * p.z).sqrt() <= 0.035 + 1e-9),
                    "{ray:?}: {t} is off the surface"
                );
            }
            match (ours, theirs) {
                (Some(a), Some(b)) => {
                    hits += 1;
                    // parry's GJK cast stops within its tolerance.
                    assert!((a - b).abs() * scale < 1e-3, "{ray:?}: {a} vs {b}");
                }
                (None, None) => {}
                // Grazing rays may fall either side of the rim.
                (a, b) => {
                    let (side, cap) = rim_distance(a.or(b).unwrap_or(0.0));
                    assert!(side.min(cap) < 1e-3, "{ray:?}: {a:?} vs {b:?}");
                }
            }
        }
        assert!(hits > 5_000, "only {hits} hits");
    }
    use crate::judging::goal::tests::nominal_scenario;
    use cablebt_core::{Fixture, Pose2D, Task, WrapDirection};
    use rand::SeedableRng;

    fn fixture(id: &str, kind: FixtureType, x: f64, y: f64, yaw: f64) -> Fixture {
        Fixture {
            id: id.into(),
            kind: Some(kind),
            pose: Pose2D { x, y, yaw },
            wrap: (kind == FixtureType::Pivot).then_some(WrapDirection::Ccw),
        }
    }

    fn small_scenario() -> Scenario {
        nominal_scenario(Task {
            board_id: "t".into(),
            route: vec![
                fixture("s", FixtureType::Start, 0.05, 0.2, 0.0),
                fixture("p", FixtureType::Pivot, 0.2, 0.3, 0.0),
                fixture("l", FixtureType::Slot, 0.35, 0.2, 0.3),
                fixture("c", FixtureType::Connector, 0.5, 0.2, 0.0),
            ],
        })
    }

    fn to_board(cloud: &PointCloud, true_pose: &Isometry3<f64>) -> Vec<(Point3<f64>, [u8; 3])> {
        cloud
            .points_in_camera_m
            .iter()
            .zip(&cloud.colours)
            .map(|(p, c)| (true_pose * p.cast::<f64>(), *c))
            .collect()
    }

    #[test]
    fn board_points_lie_on_the_board_with_spec_noise() {
        let scenario = small_scenario();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let cloud = capture(&scenario, &CameraScene::default(), &mut rng);
        let pts = to_board(&cloud, &scenario.board_from_camera_true);
        // Board pixels: 0.6 x 0.45 m at 2 mm a pixel is about 67 500 points.
        let board: Vec<f64> = pts
            .iter()
            .filter(|(p, c)| {
                c.iter().all(|&v| v < 60) && p.x > 0.02 && p.x < 0.58 && p.y > 0.02 && p.y < 0.43
            })
            .map(|(p, _)| p.z)
            .filter(|z| z.abs() < 0.01)
            .collect();
        assert!(board.len() > 55_000, "only {} board points", board.len());
        let mean = board.iter().sum::<f64>() / board.len() as f64;
        let sd =
            (board.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / board.len() as f64).sqrt();
        assert!(mean.abs() < 2e-4, "board mean z {mean}");
        assert!((sd - 0.0015).abs() < 0.0003, "board z sigma {sd}");
        assert_eq!(
            cloud.board_from_camera,
            scenario.board_from_camera_calibrated
        );
    }

    #[test]
    fn pivot_cap_is_seen_at_its_height_in_its_colour() {
        let scenario = small_scenario();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
        let cloud = capture(&scenario, &CameraScene::default(), &mut rng);
        let pts = to_board(&cloud, &scenario.board_from_camera_true);
        let yellow: Vec<&Point3<f64>> = pts
            .iter()
            .filter(|(_, c)| c[0] > 200 && c[1] > 170 && c[2] < 70)
            .map(|(p, _)| p)
            .filter(|p| (p.z - 0.040).abs() < 0.006)
            .collect();
        // Cap area pi r^2 = 452 mm^2 at 4 mm^2 a pixel: about 110 points.
        assert!(yellow.len() > 80, "{} cap points", yellow.len());
        let cx = yellow.iter().map(|p| p.x).sum::<f64>() / yellow.len() as f64;
        let cy = yellow.iter().map(|p| p.y).sum::<f64>() / yellow.len() as f64;
        assert!(
            (cx - 0.2).abs() < 0.002 && (cy - 0.3).abs() < 0.002,
            "cap at {cx} {cy}"
        );
    }

    #[test]
    fn cable_shows_white_and_occludes_the_board() {
        let scenario = small_scenario();
        let model = KinectModel::new(&scenario);
        let line: Vec<Point3<f64>> = (0..=100)
            .map(|k| Point3::new(0.1 + 0.003 * f64::from(k), 0.1, 0.002))
            .collect();
        let scene = CameraScene {
            cable_centreline_in_board_m: Some(line),
            ..CameraScene::default()
        };
        let image = model.render_depth(&scene);
        let cable_px = image
            .part
            .iter()
            .filter(|p| **p == Some(Part::Cable))
            .count();
        // 0.3 m x 4 mm at 2 mm a pixel: about 300 pixels.
        assert!((200..500).contains(&cable_px), "{cable_px} cable pixels");
        let empty = model.render_depth(&CameraScene::default());
        assert_eq!(
            empty
                .part
                .iter()
                .filter(|p| **p == Some(Part::Cable))
                .count(),
            0
        );
    }

    #[test]
    fn gripper_above_the_board_hides_what_is_under_it() {
        let scenario = small_scenario();
        let model = KinectModel::new(&scenario);
        let tcp = Isometry3::from_parts(
            Translation3::new(0.2, 0.3, 0.06),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        );
        let scene = CameraScene {
            tcp_in_board: Some(tcp),
            gripper_width_m: 0.02,
            ..CameraScene::default()
        };
        let image = model.render_depth(&scene);
        let seen_pivot = image
            .part
            .iter()
            .filter(|p| **p == Some(Part::Fixture(1)))
            .count();
        let seen_gripper = image
            .part
            .iter()
            .filter(|p| matches!(p, Some(Part::Gripper | Part::Arm)))
            .count();
        assert!(seen_gripper > 1000, "{seen_gripper} gripper and arm pixels");
        assert_eq!(
            seen_pivot, 0,
            "the pivot under the gripper should be hidden"
        );
    }

    #[test]
    fn closed_form_capsule_cast_agrees_with_parry() {
        let capsule = Capsule::new(
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.03, 0.01, -0.02),
            0.002,
        );
        let mut hits = 0;
        for i in 0..40 {
            for j in 0..40 {
                let origin = Point3::new(
                    -0.01 + 0.001 * f64::from(i),
                    -0.01 + 0.0006 * f64::from(j),
                    0.5,
                );
                let ray = Ray::new(origin, Vector3::new(0.05, 0.01, -1.0));
                let ours = capsule_ray(&capsule, &ray);
                let theirs = capsule.cast_local_ray(&ray, 10.0, true);
                assert_eq!(
                    ours.is_some(),
                    theirs.is_some(),
                    "ray {i} {j}: {ours:?} vs {theirs:?}"
                );
                if let (Some(a), Some(b)) = (ours, theirs) {
                    hits += 1;
                    assert!((a - b).abs() < 1e-7, "ray {i} {j}: {a} vs {b}");
                }
            }
        }
        assert!(hits > 20, "only {hits} rays hit");
    }

    #[test]
    fn capture_is_deterministic_for_a_seed() {
        let scenario = small_scenario();
        let a = capture(
            &scenario,
            &CameraScene::default(),
            &mut rand_pcg::Pcg64::seed_from_u64(7),
        );
        let b = capture(
            &scenario,
            &CameraScene::default(),
            &mut rand_pcg::Pcg64::seed_from_u64(7),
        );
        assert_eq!(a, b);
    }

    #[test]
    fn flying_pixels_mix_depth_and_colour_at_fixture_edges() {
        let scenario = small_scenario();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let cloud = capture(&scenario, &CameraScene::default(), &mut rng);
        let pts = to_board(&cloud, &scenario.board_from_camera_true);
        let palette = [
            spec::board::COLOUR,
            spec::start::COLOUR,
            spec::pivot::COLOUR,
            spec::slot::COLOUR,
            spec::connector::COLOUR,
        ];
        // A true surface shows a palette colour (noise sigma 2); a flying pixel
        // mixes a fixture's colour with the board's and floats between them.
        let mixed: Vec<&Point3<f64>> = pts
            .iter()
            .filter(|(_, c)| {
                palette.iter().all(|q| {
                    (0..3)
                        .map(|k| (f64::from(c[k]) - f64::from(q[k])).abs())
                        .fold(0.0, f64::max)
                        > 15.0
                })
            })
            .map(|(p, _)| p)
            .collect();
        assert!(mixed.len() > 40, "only {} flying pixels", mixed.len());
        let between = mixed.iter().filter(|p| p.z > 0.003 && p.z < 0.037).count();
        assert!(
            between * 10 > mixed.len() * 8,
            "{between} of {} mixed points float between fixture tops and board",
            mixed.len()
        );
    }
}

/// Wall-clock timing of captures, for the README's figures:
/// `cargo test --release -p cablebt-sim --lib capture_timing -- --ignored --nocapture`.
#[cfg(test)]
mod timing {
    use super::*;
    use rand::SeedableRng;

    #[test]
    #[ignore]
    fn capture_timing() {
        let task = cablebt_core::taskfile::read_task_file(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../boards/board4.json"
        )))
        .unwrap();
        let scenario = Scenario::draw(&task, 1);
        let goal = crate::judging::goal::goal_layout(&scenario).unwrap();
        let scene = CameraScene {
            cable_centreline_in_board_m: Some(goal.centreline_in_board_m.clone()),
            plug_shell_in_board: Some(goal.plug_shell_in_board),
            tcp_in_board: Some(Isometry3::from_parts(
                Translation3::new(0.3, 0.2, 0.08),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
            )),
            gripper_width_m: 0.02,
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let t0 = std::time::Instant::now();
        let model = KinectModel::new(&scenario);
        let t1 = std::time::Instant::now();
        let n = 10;
        let mut points = 0;
        for _ in 0..n {
            points = model.capture(&scene, &mut rng).points_in_camera_m.len();
        }
        let t2 = std::time::Instant::now();
        for (what, sc) in [
            ("nothing", CameraScene::default()),
            (
                "cable",
                CameraScene {
                    plug_shell_in_board: None,
                    tcp_in_board: None,
                    ..scene.clone()
                },
            ),
            (
                "gripper",
                CameraScene {
                    cable_centreline_in_board_m: None,
                    plug_shell_in_board: None,
                    ..scene.clone()
                },
            ),
        ] {
            let t = std::time::Instant::now();
            let _ = model.render_depth(&sc);
            let t_depth = t.elapsed();
            let t = std::time::Instant::now();
            let _ = model.capture(&sc, &mut rng);
            println!(
                "{what}: depth {:.1} ms, capture {:.1} ms",
                t_depth.as_secs_f64() * 1e3,
                t.elapsed().as_secs_f64() * 1e3
            );
        }
        let one_shot = {
            let t = std::time::Instant::now();
            let _ = capture(&scenario, &scene, &mut rng);
            t.elapsed()
        };
        println!(
            "static scene {:.1} ms; capture with cable ({} nodes), plug and gripper {:.1} ms ({} points); one-shot capture() {:.1} ms",
            (t1 - t0).as_secs_f64() * 1e3,
            goal.centreline_in_board_m.len(),
            (t2 - t1).as_secs_f64() * 1e3 / f64::from(n),
            points,
            one_shot.as_secs_f64() * 1e3
        );
    }
}
