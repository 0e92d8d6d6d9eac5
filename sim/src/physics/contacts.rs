//! Contacts of the cable and the plug with the static world and the fingers,
//! with Coulomb friction.
//!
//! Detection runs once a step (parry3d queries with a prediction margin
//! covering the step's motion) and keeps, per contact, the point and normal on
//! the other body in that body's frame; every substep re-measures the gap along
//! that normal from the current positions (Mueller et al. 2020). Only pairs whose
//! bounding boxes overlap are queried: fixtures first by their joint box, then
//! shape by shape.
//!
//! The board's top face is a plane; a node over the plate (at least a radius in
//! from its edges) meets it exactly where a capsule would, so those contacts are
//! made per node without a query. Segments near or beyond the plate's edges are
//! queried against the plate like any other shape.
//!
//! The solve is position-based: the normal correction `dl_n` removes the
//! penetration; friction then compares the tangential slip of the contact point
//! during the substep with the static cone `mu_s dl_n`: inside it the slip is
//! undone (sticking), outside it a kinetic correction `mu_k dl_n` opposes it
//! (Macklin et al. 2014). Both are impulses, so force = impulse / h^2.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::query::{ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher};
use parry3d_f64::shape::{Capsule, ConvexPolyhedron, Cuboid, Shape};

use crate::physics::cable::Cable;
use crate::physics::finger_shape::rounded_finger;
use crate::physics::statics::{Owner, Statics};

/// Which part of the cable a contact acts on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Body {
    /// A node (its sphere of the cable's radius).
    Node(usize),
    /// A point along segment `j` at parameter `t` in [0, 1] (capsule).
    Segment {
        /// Segment index.
        j: usize,
        /// Where along it.
        t: f64,
    },
    /// A point of the plug, in its shell frame S.
    Plug(Vector3<f64>),
}

/// What the cable or plug touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Other {
    /// A static shape, by index in [`Statics::shapes`].
    Static(usize),
    /// A finger: 0 carries the gel pad (at T's +y), 1 the other.
    Finger(usize),
}

/// One contact point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The cable part.
    pub body: Body,
    /// What it touches.
    pub other: Other,
    /// The touching point on the other body, in that body's frame (B for static).
    pub point_other: Vector3<f64>,
    /// The normal out of the other body toward the cable, in that body's frame.
    pub normal_other: Vector3<f64>,
    /// Static friction coefficient.
    pub mu_static: f64,
    /// Kinetic friction coefficient.
    pub mu_kinetic: f64,
    /// Normal impulse summed over the step, kg m / s... as positional impulse, kg m.
    pub impulse_normal: f64,
    /// Friction impulse on the cable summed over the step, in B, kg m.
    pub impulse_friction: Vector3<f64>,
}

/// Friction coefficients of the trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Against the board and table (static).
    pub board: f64,
    /// Against fixtures (static).
    pub fixture: f64,
    /// Against the fingers and gel pad (static).
    pub finger: f64,
    /// Kinetic over static.
    pub kinetic_ratio: f64,
}

/// Poses of the two fingers (box frames) and their half extents.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerPoses {
    /// Box frames in B; 0 is the gel finger.
    pub pose: [Isometry3<f64>; 2],
    /// Half extents of a finger box, m.
    pub half_extents: Vector3<f64>,
}

/// Index in [`plug_boxes`] of the wall closing the shell's open half: it
/// passes a connector's tongue.
pub const PLUG_WALL_BOX: usize = 1;

/// The plug's collision boxes in S: (centre in S, half extents): the contact
/// carrier filling the shell's +y half, the thin wall closing its open -y half
/// ([`PLUG_WALL_BOX`]; the receptacle's tongue goes in between), the
/// overmould.
pub fn plug_boxes() -> [(Vector3<f64>, Vector3<f64>); 3] {
    use cablebt_core::spec::plug::*;
    let [sx, sy, sl] = SHELL_SIZE_M;
    let [ox, oy, ol] = OVERMOULD_SIZE_M;
    let wall = cablebt_core::spec::sim_model::PLUG_SHELL_WALL_M;
    let side = CARRIER_SIDE_Y.signum();
    [
        (
            Vector3::new(0.0, side * 0.25 * sy, -0.5 * sl),
            Vector3::new(0.5 * sx, 0.25 * sy, 0.5 * sl),
        ),
        (
            Vector3::new(0.0, -side * (0.5 * sy - 0.5 * wall), -0.5 * sl),
            Vector3::new(0.5 * sx, 0.5 * wall, 0.5 * sl),
        ),
        (
            Vector3::new(0.0, 0.0, -sl - 0.5 * ol),
            Vector3::new(0.5 * ox, 0.5 * oy, 0.5 * ol),
        ),
    ]
}

/// Finds the contacts for the coming step.
#[derive(Debug, Default)]
pub struct Detector {
    manifold: ContactManifold<(), ()>,
    /// The rounded finger for the half extents it was built for (`None`
    /// inside: its hull could not be built).
    finger: Option<(Vector3<f64>, Option<ConvexPolyhedron>)>,
}

impl Detector {
    /// A detector.
    pub fn new() -> Detector {
        Detector {
            manifold: ContactManifold::new(),
            finger: None,
        }
    }

    fn manifold(
        &mut self,
        pos12: &Isometry3<f64>,
        s1: &dyn Shape,
        s2: &dyn Shape,
        prediction: f64,
    ) -> bool {
        self.manifold.clear();
        self.manifold.points.clear();
        let ok = DefaultQueryDispatcher
            .contact_manifold_convex_convex(
                pos12,
                s1,
                s2,
                None,
                None,
                prediction,
                &mut self.manifold,
            )
            .is_ok();
        ok && !self.manifold.points.is_empty()
    }

    /// Every contact of the cable (nodes and segments whose `awake` flag is set)
    /// and the plug with the static world and the fingers, within `margin_m`
    /// plus each part's own motion over `dt`.
    #[allow(clippy::too_many_arguments)]
    pub fn detect(
        &mut self,
        cable: &Cable,
        seg_awake: &[bool],
        statics: &Statics,
        fingers: Option<&FingerPoses>,
        skip_finger_segment: &[bool],
        friction: &Friction,
        margin_m: f64,
        dt: f64,
        out: &mut Vec<Contact>,
    ) {
        out.clear();
        let r = cable.params.radius_m;
        let mk = |body, other, point: Vector3<f64>, normal: Vector3<f64>, mu: f64| Contact {
            body,
            other,
            point_other: point,
            normal_other: normal,
            mu_static: mu,
            mu_kinetic: mu * friction.kinetic_ratio,
            impulse_normal: 0.0,
            impulse_friction: Vector3::zeros(),
        };
        let mu_of = |owner: Owner| match owner {
            Owner::Board | Owner::Table => friction.board,
            Owner::Fixture(_) => friction.fixture,
        };
        let n_nodes = cable.nodes();
        let table_z = statics.shapes[statics.table].aabb.maxs.z;
        let plug_node = if cable.plug.is_some() {
            Some(n_nodes - 1)
        } else {
            None
        };
        // Nodes against the board's plane (and the table beyond it).
        for k in 0..n_nodes {
            if Some(k) == plug_node {
                continue;
            }
            let awake_here = (k > 0 && seg_awake[k - 1]) || (k < seg_awake.len() && seg_awake[k]);
            if !awake_here {
                continue;
            }
            let x = cable.x[k];
            let m = margin_m + cable.v[k].norm() * dt;
            if statics.over_board(x.x, x.y, r) {
                if x.z - r < m && x.z > -r {
                    out.push(mk(
                        Body::Node(k),
                        Other::Static(statics.board),
                        Vector3::new(x.x, x.y, 0.0),
                        Vector3::z(),
                        friction.board,
                    ));
                }
            } else if x.z - r < table_z + m {
                out.push(mk(
                    Body::Node(k),
                    Other::Static(statics.table),
                    Vector3::new(x.x, x.y, table_z),
                    Vector3::z(),
                    friction.board,
                ));
            }
        }
        // Segments against fixtures, the plate's edges and the fingers.
        let board_aabb = statics.shapes[statics.board].aabb;
        let finger_aabbs = fingers.map(|f| {
            let cuboid = Cuboid::new(f.half_extents);
            [
                cuboid.compute_aabb(&f.pose[0]),
                cuboid.compute_aabb(&f.pose[1]),
            ]
        });
        // The rounded finger for these half extents, built once and kept; taken
        // out for the segments' loop (`manifold` borrows the detector) and put
        // back after it. A hull that could not be built leaves the plain box.
        let finger_cuboid = fingers.map(|f| Cuboid::new(f.half_extents));
        if let Some(f) = fingers
            && self
                .finger
                .as_ref()
                .is_none_or(|(h, _)| *h != f.half_extents)
        {
            self.finger = Some((f.half_extents, rounded_finger(&f.half_extents)));
        }
        let finger_cache = self.finger.take();
        let finger_shape: Option<&dyn Shape> = match (&finger_cache, &finger_cuboid) {
            (Some((_, Some(p))), _) => Some(p),
            (_, Some(c)) => Some(c),
            _ => None,
        };
        for (j, awake) in seg_awake.iter().enumerate().take(cable.segments()) {
            if !awake {
                continue;
            }
            let (a, b) = (cable.x[j], cable.x[j + 1]);
            let m = margin_m + cable.v[j].norm().max(cable.v[j + 1].norm()) * dt;
            let seg_aabb = Aabb::new(
                Point3::from(a.inf(&b)) - Vector3::repeat(r + m),
                Point3::from(a.sup(&b)) + Vector3::repeat(r + m),
            );
            let capsule = Capsule::new(Point3::from(a), Point3::from(b), r);
            let axis = b - a;
            let len2 = axis.norm_squared().max(1e-18);
            let param = |p: &Point3<f64>| ((p.coords - a).dot(&axis) / len2).clamp(0.0, 1.0);
            // Plate edges: only where an end is not well inside the plate.
            let near_edge =
                !(statics.over_board(a.x, a.y, r + m) && statics.over_board(b.x, b.y, r + m));
            if near_edge && seg_aabb.intersects(&board_aabb) {
                let s = &statics.shapes[statics.board];
                if self.manifold(&s.pose, &capsule, s.shape.as_ref(), m) {
                    for p in &self.manifold.points {
                        let point = s.pose * p.local_p2;
                        let normal = s.pose.rotation * self.manifold.local_n2;
                        // The top face is handled per node.
                        if normal.z > 0.99
                            && point.z > -1e-9
                            && statics.over_board(point.x, point.y, r)
                        {
                            continue;
                        }
                        out.push(mk(
                            Body::Segment {
                                j,
                                t: param(&p.local_p1),
                            },
                            Other::Static(statics.board),
                            point.coords,
                            normal,
                            friction.board,
                        ));
                    }
                }
            }
            for fixture in &statics.fixtures {
                if !seg_aabb.intersects(&fixture.aabb) {
                    continue;
                }
                for index in fixture.shapes.clone() {
                    let s = &statics.shapes[index];
                    if s.is_clamp && j == 0 {
                        continue;
                    }
                    if !seg_aabb.intersects(&s.aabb) {
                        continue;
                    }
                    if self.manifold(&s.pose, &capsule, s.shape.as_ref(), m) {
                        for p in &self.manifold.points {
                            out.push(mk(
                                Body::Segment {
                                    j,
                                    t: param(&p.local_p1),
                                },
                                Other::Static(index),
                                (s.pose * p.local_p2).coords,
                                s.pose.rotation * self.manifold.local_n2,
                                mu_of(s.owner),
                            ));
                        }
                    }
                }
            }
            if let (Some(f), Some(boxes), Some(shape)) = (fingers, &finger_aabbs, finger_shape) {
                if skip_finger_segment.get(j).copied().unwrap_or(false) {
                    continue;
                }
                for (i, finger_box) in boxes.iter().enumerate() {
                    if !seg_aabb.intersects(finger_box) {
                        continue;
                    }
                    if self.manifold(&f.pose[i], &capsule, shape, m) {
                        for p in &self.manifold.points {
                            out.push(mk(
                                Body::Segment {
                                    j,
                                    t: param(&p.local_p1),
                                },
                                Other::Finger(i),
                                p.local_p2.coords,
                                self.manifold.local_n2,
                                friction.finger,
                            ));
                        }
                    }
                }
            }
        }
        self.finger = finger_cache;
        // The plug's two boxes.
        if let Some(plug) = &cable.plug {
            // A resting plug is skipped; a held one is asleep too (kinematic)
            // but still meets the static world: its push is the plug's force
            // on the fingers (`plug_grip`), and without it a held plug passed
            // through the housing and the receptacle's key.
            if !plug.awake && !plug.held {
                return;
            }
            let shell = plug.shell_in_board();
            let m = margin_m + (plug.vel.norm() + plug.omega.norm() * 0.04) * dt;
            if !m.is_finite() {
                // A plug whose state is no longer a number has nothing to
                // collide with; the step goes on (the referee then finds it
                // outside every fixture) rather than aborting the process.
                tracing::warn!("plug state is not finite; its contacts are skipped");
                return;
            }
            for (part, (centre, half)) in plug_boxes().into_iter().enumerate() {
                let box_pose = shell * nalgebra::Translation3::from(centre);
                let cuboid = Cuboid::new(half);
                let aabb = cuboid.compute_aabb(&box_pose).loosened(m);
                let query = |this: &mut Detector, index: usize, out: &mut Vec<Contact>| {
                    let s = &statics.shapes[index];
                    if !aabb.intersects(&s.aabb) || (part == PLUG_WALL_BOX && s.is_tongue) {
                        return;
                    }
                    let pos12 = box_pose.inv_mul(&s.pose);
                    if this.manifold(&pos12, &cuboid, s.shape.as_ref(), m) {
                        let n = box_pose.rotation * this.manifold.local_n1;
                        for p in &this.manifold.points {
                            let on_plug = centre + p.local_p1.coords;
                            let on_other = s.pose * p.local_p2;
                            out.push(mk(
                                Body::Plug(on_plug),
                                Other::Static(index),
                                on_other.coords,
                                -n,
                                mu_of(s.owner),
                            ));
                        }
                    }
                };
                query(self, statics.board, out);
                query(self, statics.table, out);
                for fixture in &statics.fixtures {
                    if !aabb.intersects(&fixture.aabb) {
                        continue;
                    }
                    for index in fixture.shapes.clone() {
                        query(self, index, out);
                    }
                }
                if let Some(f) = fingers {
                    let finger = Cuboid::new(f.half_extents);
                    for i in 0..2 {
                        let pos12 = box_pose.inv_mul(&f.pose[i]);
                        if self.manifold(&pos12, &cuboid, &finger, m) {
                            for p in &self.manifold.points {
                                out.push(mk(
                                    Body::Plug(centre + p.local_p1.coords),
                                    Other::Finger(i),
                                    p.local_p2.coords,
                                    self.manifold.local_n2,
                                    friction.finger,
                                ));
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Where a contact's cable point is now and where it was at the substep's start,
/// and its generalised inverse mass along `n`.
fn body_point(cable: &Cable, body: &Body, n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, f64) {
    let r = cable.params.radius_m;
    match *body {
        Body::Node(k) => (
            cable.x[k] - n * r,
            cable.x_prev[k] - n * r,
            cable.inv_mass_along(k, n),
        ),
        Body::Segment { j, t } => {
            let now = cable.x[j] * (1.0 - t) + cable.x[j + 1] * t - n * r;
            let prev = cable.x_prev[j] * (1.0 - t) + cable.x_prev[j + 1] * t - n * r;
            let w = (1.0 - t) * (1.0 - t) * cable.inv_mass_along(j, n)
                + t * t * cable.inv_mass_along(j + 1, n);
            (now, prev, w)
        }
        Body::Plug(local) => match &cable.plug {
            Some(p) => {
                let now = p.point(&local);
                let prev = p.com_prev + p.rot_prev * (local - p.com_in_shell);
                (now, prev, p.inv_mass_at(&now, n))
            }
            None => (Vector3::zeros(), Vector3::zeros(), 0.0),
        },
    }
}

/// The gap of a contact with a static shape from the current positions,
/// measured along its stored normal (negative: penetrating); `None` for a
/// finger contact.
pub fn static_gap(cable: &Cable, c: &Contact) -> Option<f64> {
    let Other::Static(_) = c.other else {
        return None;
    };
    let (p_now, _, _) = body_point(cable, &c.body, &c.normal_other);
    Some(c.normal_other.dot(&(p_now - c.point_other)))
}

fn apply_to_body(cable: &mut Cable, body: &Body, impulse: &Vector3<f64>, at: &Vector3<f64>) {
    match *body {
        Body::Node(k) => cable.apply(k, impulse),
        Body::Segment { j, t } => {
            cable.apply(j, &(impulse * (1.0 - t)));
            cable.apply(j + 1, &(impulse * t));
        }
        Body::Plug(_) => {
            let n = cable.nodes() - 1;
            if let Some(p) = &mut cable.plug {
                p.apply_at(at, impulse);
                cable.x[n] = p.attach();
            }
        }
    }
}

fn inv_mass_of(cable: &Cable, body: &Body, n: &Vector3<f64>, at: &Vector3<f64>) -> f64 {
    match *body {
        Body::Node(k) => cable.inv_mass_along(k, n),
        Body::Segment { j, t } => {
            (1.0 - t) * (1.0 - t) * cable.inv_mass_along(j, n)
                + t * t * cable.inv_mass_along(j + 1, n)
        }
        Body::Plug(_) => cable.plug.as_ref().map_or(0.0, |p| p.inv_mass_at(at, n)),
    }
}

/// Smallest share of a free node's inverse mass a contact point must have for
/// the contact to be projected: 1 % (a segment contact within a tenth of the
/// segment from its held end).
pub const MIN_INV_MASS_SHARE: f64 = 0.01;

/// Whether a finger contact lies on finger `i`'s inner face (the pad side,
/// facing the other finger) or its inner edges: its normal, in the finger's
/// frame, points toward the other finger by more than 30 degrees' worth.
#[inline]
pub fn on_inner_face(i: usize, normal_in_finger: &Vector3<f64>) -> bool {
    let toward_other = if i == 0 { -1.0 } else { 1.0 };
    normal_in_finger.y * toward_other > INNER_FACE_MIN_NORMAL
}

/// Smallest component of a finger contact's normal toward the other finger
/// for the contact to count as one on the inner face (see [`on_inner_face`]).
pub const INNER_FACE_MIN_NORMAL: f64 = 0.5;

/// Projects every contact once, with friction. `fingers_now` / `fingers_prev`
/// are the finger poses at the end and start of the substep.
///
/// `squeeze_budget`: while the fingers press with grip force `F` (force
/// control), the normal impulse that each finger's inner face may exert on
/// the cable this substep (`F h^2`, less what the pinched nodes take): the
/// fingers cannot squeeze the cable between them harder than the gripper
/// pushes, so a contact beyond the budget is left partly unresolved (the
/// finger yields), and its friction is bounded by the normal impulse it got.
pub fn solve(
    cable: &mut Cable,
    contacts: &mut [Contact],
    fingers_now: Option<&FingerPoses>,
    fingers_prev: Option<&FingerPoses>,
    squeeze_budget: Option<f64>,
) {
    let min_w = MIN_INV_MASS_SHARE * cable.node_inv_mass;
    let r = cable.params.radius_m;
    let mut budget = [squeeze_budget.unwrap_or(f64::INFINITY); 2];
    for c in contacts.iter_mut() {
        if let (Body::Node(k), Other::Static(_)) = (c.body, c.other)
            && let Some(w) = cable.plain_inv_mass(k)
        {
            solve_node_on_static(cable, c, k, w, min_w, r);
            continue;
        }
        let (point, normal, point_prev) = match c.other {
            Other::Static(_) => (c.point_other, c.normal_other, c.point_other),
            Other::Finger(i) => match (fingers_now, fingers_prev) {
                (Some(now), Some(prev)) => (
                    now.pose[i] * Point3::from(c.point_other),
                    now.pose[i].rotation * c.normal_other,
                    prev.pose[i] * Point3::from(c.point_other),
                )
                    .into_vectors(),
                _ => continue,
            },
        };
        let (p_now, p_prev, w) = body_point(cable, &c.body, &normal);
        let gap = normal.dot(&(p_now - point));
        // A point the cable cannot move along the normal, or hardly (a segment's
        // contact next to its held end, a sliding node pushed almost along the
        // pinch's normal): the holder takes it. Projecting it would move the
        // free end by the gap divided by its small share.
        if gap >= 0.0 || w <= min_w {
            continue;
        }
        let mut dl = -gap / w;
        if let Other::Finger(i) = c.other
            && squeeze_budget.is_some()
            && !matches!(c.body, Body::Plug(_))
            && on_inner_face(i, &c.normal_other)
        {
            dl = dl.min(budget[i]);
            budget[i] -= dl;
            if dl <= 0.0 {
                continue;
            }
        }
        apply_to_body(cable, &c.body, &(normal * dl), &p_now);
        c.impulse_normal += dl;
        // Friction on the slip of the contact point during the substep.
        let (p_after, _, _) = body_point(cable, &c.body, &normal);
        let rel = (p_after - p_prev) - (point - point_prev);
        let slip = rel - normal * rel.dot(&normal);
        let Some(impulse) = friction_impulse(c, &slip, dl, |dir| {
            inv_mass_of(cable, &c.body, dir, &p_after)
        }) else {
            continue;
        };
        apply_to_body(cable, &c.body, &impulse, &p_after);
        c.impulse_friction += impulse;
    }
}

/// Coulomb friction on a contact's slip over the substep, given the normal
/// impulse `dl` and the inverse mass along a direction: the impulse that stops
/// the slip where static friction can, else kinetic friction against it;
/// `None` without slip or without anything to move.
#[inline]
fn friction_impulse(
    c: &Contact,
    slip: &Vector3<f64>,
    dl: f64,
    inv_mass_along: impl FnOnce(&Vector3<f64>) -> f64,
) -> Option<Vector3<f64>> {
    let s = slip.norm();
    if s < 1e-15 {
        return None;
    }
    let dir = slip / s;
    let wt = inv_mass_along(&dir);
    if wt <= 0.0 {
        return None;
    }
    let stick = s / wt;
    let f = if stick <= c.mu_static * dl {
        stick
    } else {
        c.mu_kinetic * dl
    };
    Some(-dir * f)
}

/// [`solve`] for a node whose inverse mass is the scalar `w` against a static
/// shape: the same projection and friction without the general body lookups.
#[inline]
fn solve_node_on_static(cable: &mut Cable, c: &mut Contact, k: usize, w: f64, min_w: f64, r: f64) {
    let normal = c.normal_other;
    let p_now = cable.x[k] - normal * r;
    let gap = normal.dot(&(p_now - c.point_other));
    if gap >= 0.0 || w <= min_w {
        return;
    }
    let dl = -gap / w;
    cable.x[k] += normal * (dl * w);
    c.impulse_normal += dl;
    let p_after = cable.x[k] - normal * r;
    let rel = p_after - (cable.x_prev[k] - normal * r);
    let slip = rel - normal * rel.dot(&normal);
    if let Some(impulse) = friction_impulse(c, &slip, dl, |_| w) {
        cable.x[k] += impulse * w;
        c.impulse_friction += impulse;
    }
}

trait IntoVectors {
    fn into_vectors(self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>);
}

impl IntoVectors for (Point3<f64>, Vector3<f64>, Point3<f64>) {
    fn into_vectors(self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        (self.0.coords, self.1, self.2.coords)
    }
}
