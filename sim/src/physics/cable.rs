//! The cable: a discrete Cosserat rod (positions and quaternions) and the plug
//! at its free end, with the rod's own constraints.
//!
//! Data are laid out as structures of arrays, one entry a node (positions,
//! velocities) or a segment (orientations). Node `k` sits between segments
//! `k - 1` and `k`; segment `j` joins nodes `j` and `j + 1` and carries the
//! material frame `q[j]` whose third axis d3 is the segment's tangent at rest.
//!
//! Constraints (XPBD with small steps: one projection a substep, multipliers
//! reset every substep, Macklin et al. 2019):
//! - **stretch**, `|x[j+1] - x[j]| - l = 0` with compliance `l / EA`, solved
//!   exactly along the whole chain by one Newton step of a tridiagonal system
//!   a substep ([`Cable::solve_stretch`]);
//! - **shear**, the part of `x[j+1] - x[j]` normal to d3 vanishes (Kugelstadt and
//!   Schoemer 2018, rotation-vector form), Gauss-Seidel in two colours (even
//!   segments, then odd: one colour's projections share no node);
//! - **bend and twist**, the Darboux vector `2 Im(q[j]^-1 q[j+1])` (rotation from
//!   one frame to the next, in frame j) equals its rest value with compliance
//!   `l / EI` about d1 and d2 and `l / GJ` about d3 and stiffness-proportional
//!   damping, Gauss-Seidel in two colours (pairs of one colour share no frame;
//!   the damping, over three nodes a pair, in three);
//! - the **clamp** holds node 0 and a fixed frame before segment 0; the **plug** is
//!   a rigid body whose rear face centre *is* the last node, joined to the last
//!   segment by a stiff bend-twist joint.
//!
//! Every loop runs only over the busy runs ([`Cable::ranges`]); the most common
//! case (plain nodes, two free frames) is written out on scalars beside the
//! general projection, which it equals.
//!
//! Every node has a [`Mobility`] for the substep: free, fixed (clamped,
//! asleep, or stuck in the grip: moved by something else; constraints meet it as
//! infinitely heavy and record the force they would exert on it in
//! [`Cable::reaction`]), or free only in a plane (sliding between the fingers).

use nalgebra::{Matrix3, Point3, UnitQuaternion, Vector3};

use cablebt_core::spec;

use super::plug::Plug;

/// How a node may move during a substep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mobility {
    /// Moves under its inertia and the constraints.
    Free,
    /// Moved only by its owner (clamp, grip, sleep); constraints record their
    /// reaction on it instead.
    Fixed,
    /// Moves freely in the plane normal to the vector (pinched between fingers,
    /// sliding); constraints record the normal part of their reaction.
    Plane(Vector3<f64>),
}

/// `q` turned by the small world rotation vector `dtheta` (first order,
/// renormalised).
///
/// The renormalisation is one Newton step of `1 / sqrt(|q|^2)` about 1: for
/// `|q|^2 = 1 + e` it leaves an error of order `e^2` (`e = |dtheta|^2 / 4`,
/// mostly below 1e-6 for the corrections of a substep) without a square root or
/// a division on the solver's critical path. Turns with `e` above 1e-3 (a
/// rigid body's first contact) normalise exactly. Every substep ends with one
/// more renormalisation ([`Cable::update_velocities`]), which leaves the frames
/// unit to rounding.
#[inline]
pub fn rotate_by(q: &UnitQuaternion<f64>, dtheta: &Vector3<f64>) -> UnitQuaternion<f64> {
    let qq = q.quaternion();
    let w = nalgebra::Quaternion::from_parts(0.0, *dtheta);
    renormalised(qq + (w * qq) * 0.5)
}

/// `q` scaled to unit length: by one Newton step of `1 / sqrt(|q|^2)` when
/// `|q|^2` is within 1e-3 of 1 (error of order `(|q|^2 - 1)^2`), exactly otherwise.
#[inline]
pub fn renormalised(q: nalgebra::Quaternion<f64>) -> UnitQuaternion<f64> {
    let n2 = q.norm_squared();
    if (n2 - 1.0).abs() > 1e-3 {
        return UnitQuaternion::new_normalize(q);
    }
    UnitQuaternion::new_unchecked(q * (0.5 * (3.0 - n2)))
}

/// The third material axis d3 (the tangent) of frame `q`: the rotation's last column.
#[inline]
pub fn tangent_of(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    Vector3::new(
        2.0 * (x * z + w * y),
        2.0 * (y * z - w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Angular velocity (world) that turns `from` into `to` in `h` seconds.
#[inline]
pub fn angular_velocity(
    from: &UnitQuaternion<f64>,
    to: &UnitQuaternion<f64>,
    h: f64,
) -> Vector3<f64> {
    angular_velocity_with(from, to, 2.0 / h)
}

/// [`angular_velocity`] given `2 / h`.
#[inline]
fn angular_velocity_with(
    from: &UnitQuaternion<f64>,
    to: &UnitQuaternion<f64>,
    two_over_h: f64,
) -> Vector3<f64> {
    let d = to * from.inverse();
    let v = d.imag() * two_over_h;
    if d.w < 0.0 { -v } else { v }
}

/// Rotation vector (first order: twice the imaginary part, sign-fixed) of the
/// rotation from frame `a` to frame `b`, expressed in frame `a`.
#[inline]
pub fn darboux(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> Vector3<f64> {
    let r = a.inverse() * b;
    let v = r.imag() * 2.0;
    if r.w < 0.0 { -v } else { v }
}

/// Largest substep the rotational inertia floor is laid out for, s (1 ms / 8).
pub const DESIGN_SUBSTEP_S: f64 = 0.001 / 8.0;
/// Bound on `h^2 / I` against the stiffest bend-twist compliance `l / K`.
pub const INERTIA_FLOOR_RATIO: f64 = 0.02;

/// The smallest rotational inertia a segment is given, kg m^2.
///
/// XPBD with one projection a substep and multipliers reset every substep
/// realises a compliance of `alpha + h^2 / I` instead of `alpha`; a 4 mm cable's
/// true segment inertia makes `h^2 / I` as large as `alpha = l / EI`, which would
/// halve the bending stiffness. The segments' rotational inertia is raised so that
/// `h^2 / I <= INERTIA_FLOOR_RATIO * l / max(EI, GJ)` at [`DESIGN_SUBSTEP_S`]
/// (rotary inertia only; the mass and its distribution along the cable are
/// untouched, so statics and the low bending modes keep their values).
pub fn rotational_inertia_floor(params: &RodParams) -> f64 {
    let k = params
        .bending_stiffness_nm2
        .max(params.torsional_stiffness_nm2);
    DESIGN_SUBSTEP_S * DESIGN_SUBSTEP_S * k / (INERTIA_FLOOR_RATIO * params.segment_length_m)
}

/// The rod's physical parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodParams {
    /// Rest length of a segment, m.
    pub segment_length_m: f64,
    /// Radius, m.
    pub radius_m: f64,
    /// Linear density, kg/m.
    pub linear_density_kg_per_m: f64,
    /// Bending stiffness EI, N m^2.
    pub bending_stiffness_nm2: f64,
    /// Torsional stiffness GJ, N m^2.
    pub torsional_stiffness_nm2: f64,
    /// Axial stiffness EA, N.
    pub axial_stiffness_n: f64,
    /// Stiffness-proportional damping of bend and twist, s.
    pub bend_damping_s: f64,
}

impl RodParams {
    /// The spec's cable with bending and torsional stiffness `ei`, `gj`.
    pub fn cable(ei: f64, gj: f64) -> RodParams {
        RodParams {
            segment_length_m: crate::scenario::cable_segment_length_m(),
            radius_m: 0.5 * spec::cable::DIAMETER_M,
            linear_density_kg_per_m: spec::cable::LINEAR_DENSITY_KG_PER_M,
            bending_stiffness_nm2: ei,
            torsional_stiffness_nm2: gj,
            axial_stiffness_n: spec::sim_model::CABLE_AXIAL_STIFFNESS_N,
            bend_damping_s: spec::sim_model::CABLE_BEND_DAMPING_S,
        }
    }
}

/// The cable and its plug.
#[derive(Debug, Clone)]
pub struct Cable {
    /// Parameters.
    pub params: RodParams,
    /// Node positions in B, m (segments + 1).
    pub x: Vec<Vector3<f64>>,
    /// Node positions at the start of the substep.
    pub x_prev: Vec<Vector3<f64>>,
    /// Node velocities, m/s.
    pub v: Vec<Vector3<f64>>,
    /// Node mobility for the substep.
    pub mobility: Vec<Mobility>,
    /// Positional impulses the constraints would have applied to fixed nodes
    /// (and the normal part on plane nodes) during the current substep, kg m.
    pub reaction: Vec<Vector3<f64>>,
    /// Segment material frames in B.
    pub q: Vec<UnitQuaternion<f64>>,
    /// Frames at the start of the substep.
    pub q_prev: Vec<UnitQuaternion<f64>>,
    /// Segment angular velocities in B, rad/s.
    pub omega: Vec<Vector3<f64>>,
    /// Whether a segment's frame is held (both its nodes fixed).
    pub q_fixed: Vec<bool>,
    /// Whether a segment takes part in the substep's solve (false when its
    /// frame and both its nodes are held: asleep, clamped, gripped).
    pub busy: Vec<bool>,
    /// Maximal runs of busy segments: the only places the substep works on.
    pub ranges: Vec<std::ops::Range<usize>>,
    /// Rest Darboux vectors between neighbouring frames (the cable's permanent
    /// set), segments - 1.
    pub rest_darboux: Vec<Vector3<f64>>,
    /// Largest elastic rotation between neighbouring frames before the set
    /// yields, rad (the yield curvature times the segment length).
    pub yield_rotation_rad: f64,
    /// The clamp's frame before segment 0, if node 0 is clamped.
    pub clamp_frame: Option<UnitQuaternion<f64>>,
    /// The plug at the last node, if any.
    pub plug: Option<Plug>,
    /// Inverse mass of an inner node, 1/kg.
    pub node_inv_mass: f64,
    /// Inverse mass of an end node (half a segment), 1/kg.
    pub end_inv_mass: f64,
    /// Inverse (isotropic) rotational inertia of a segment, 1/(kg m^2).
    pub seg_inv_inertia: f64,
    /// Per node, for the substep: whether its mobility is plain (free or fixed,
    /// not sliding in a plane, not the plug's node), so that `node_w`
    /// is its inverse mass along every direction.
    node_plain: Vec<bool>,
    /// Per node: the inverse mass a constraint meets where `node_plain` (0 when fixed).
    node_w: Vec<f64>,
    stretch_scratch: StretchScratch,
}

#[derive(Debug, Clone, Default)]
struct StretchScratch {
    n: Vec<Vector3<f64>>,
    c: Vec<f64>,
    diag: Vec<f64>,
    upper: Vec<f64>,
    rhs: Vec<f64>,
    active: Vec<bool>,
}

/// Material frames along a polyline by parallel transport, starting from `d1`
/// (made normal to the first tangent).
pub fn transported_frames(
    points: &[Vector3<f64>],
    first_d1: &Vector3<f64>,
) -> Vec<UnitQuaternion<f64>> {
    let mut frames = Vec::with_capacity(points.len().saturating_sub(1));
    let mut prev_t: Option<Vector3<f64>> = None;
    let mut d1 = *first_d1;
    for w in points.windows(2) {
        let t = (w[1] - w[0]).normalize();
        if let Some(pt) = prev_t
            && let Some(rot) = UnitQuaternion::rotation_between(&pt, &t)
        {
            d1 = rot * d1;
        }
        d1 = (d1 - t * d1.dot(&t)).normalize();
        let d2 = t.cross(&d1);
        let m = nalgebra::Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[d1, d2, t]));
        frames.push(UnitQuaternion::from_rotation_matrix(&m));
        prev_t = Some(t);
    }
    frames
}

impl Cable {
    /// A cable through `points` (one a node, equally spaced at the segment
    /// length), with material frames transported from `first_d1`; node 0 clamped
    /// to `clamp_frame` if given; a plug at the end if `with_plug`, lying along
    /// the last segment with its thickness along the last frame's d1.
    pub fn new(
        params: RodParams,
        points: &[Point3<f64>],
        first_d1: &Vector3<f64>,
        clamp_frame: Option<UnitQuaternion<f64>>,
        with_plug: bool,
    ) -> Cable {
        let x: Vec<Vector3<f64>> = points.iter().map(|p| p.coords).collect();
        let n_nodes = x.len();
        let n_seg = n_nodes - 1;
        let l = params.segment_length_m;
        let seg_mass = params.linear_density_kg_per_m * l;
        let r = params.radius_m;
        let seg_inertia = seg_mass * (3.0 * r * r + l * l) / 12.0;
        let seg_inertia = seg_inertia.max(rotational_inertia_floor(&params));
        let q = transported_frames(&x, first_d1);
        let mut mobility = vec![Mobility::Free; n_nodes];
        if clamp_frame.is_some() {
            mobility[0] = Mobility::Fixed;
        }
        let plug = if with_plug {
            let last = q[n_seg - 1];
            // S: z along d3, y along d1, x = y x z = -d2.
            let d1 = last * Vector3::x();
            let d2 = last * Vector3::y();
            let d3 = last * Vector3::z();
            let m =
                nalgebra::Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[-d2, d1, d3]));
            let rot = UnitQuaternion::from_rotation_matrix(&m);
            let [_, _, sl] = spec::plug::SHELL_SIZE_M;
            let [_, _, ol] = spec::plug::OVERMOULD_SIZE_M;
            let tip = x[n_seg] + d3 * (sl + ol);
            let mut plug = Plug::new(nalgebra::Isometry3::from_parts(tip.into(), rot));
            plug.joint_rest = last.inverse() * rot;
            Some(plug)
        } else {
            None
        };
        let mut cable = Cable {
            params,
            x_prev: x.clone(),
            v: vec![Vector3::zeros(); n_nodes],
            reaction: vec![Vector3::zeros(); n_nodes],
            x,
            mobility,
            q_prev: q.clone(),
            omega: vec![Vector3::zeros(); n_seg],
            q_fixed: vec![false; n_seg],
            busy: vec![true; n_seg],
            ranges: std::iter::once(0..n_seg).collect(),
            rest_darboux: (0..n_seg.saturating_sub(1))
                .map(|j| darboux(&q[j], &q[j + 1]))
                .collect(),
            yield_rotation_rad: spec::sim_model::CABLE_YIELD_CURVATURE_PER_M * l,
            q,
            clamp_frame,
            plug,
            node_inv_mass: 1.0 / seg_mass,
            end_inv_mass: 2.0 / seg_mass,
            seg_inv_inertia: 1.0 / seg_inertia,
            node_plain: Vec::new(),
            node_w: Vec::new(),
            stretch_scratch: StretchScratch::default(),
        };
        cable.refresh_busy();
        cable
    }

    /// Number of segments.
    pub fn segments(&self) -> usize {
        self.q.len()
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.x.len()
    }

    /// Recomputes [`Cable::busy`] and the per-node inverse masses from the
    /// mobilities, the held frames and the plug's state. Called whenever any of
    /// them changes (the world does so at the start of every substep that may
    /// change them).
    pub fn refresh_busy(&mut self) {
        let n = self.x.len();
        self.node_plain.resize(n, false);
        self.node_w.resize(n, 0.0);
        for (k, ((plain, w), mobility)) in self
            .node_plain
            .iter_mut()
            .zip(&mut self.node_w)
            .zip(&self.mobility)
            .enumerate()
        {
            (*plain, *w) = match mobility {
                Mobility::Free => (true, self.node_inv_mass),
                Mobility::Fixed => (true, 0.0),
                Mobility::Plane(_) => (false, 0.0),
            };
            if k == 0 && *w > 0.0 {
                *w = self.end_inv_mass;
            }
        }
        if n > 0 {
            if n > 1 && self.node_w[n - 1] > 0.0 {
                self.node_w[n - 1] = self.end_inv_mass;
            }
            if self.plug.is_some() {
                (self.node_plain[n - 1], self.node_w[n - 1]) = (false, 0.0);
            }
        }
        let plug_still = self.plug.as_ref().is_some_and(|p| !p.awake);
        for j in 0..self.q.len() {
            let fixed_b = if j + 2 == n && self.plug.is_some() {
                plug_still
            } else {
                matches!(self.mobility[j + 1], Mobility::Fixed)
            };
            // Node j is never the plug's (it has a segment after it).
            let fixed_a = matches!(self.mobility[j], Mobility::Fixed);
            self.busy[j] = !(self.q_fixed[j] && fixed_a && fixed_b);
        }
        // Held nodes outside every busy run keep no velocity of their own, and
        // their start-of-substep state is where they are (the substep updates
        // only the runs; owners that move held nodes call `owner_moves`).
        for k in 0..n {
            let near_busy = (k > 0 && self.busy[k - 1]) || (k < self.q.len() && self.busy[k]);
            if !near_busy {
                if !self.is_plug_node(k) {
                    self.v[k] = Vector3::zeros();
                }
                self.x_prev[k] = self.x[k];
                self.reaction[k] = Vector3::zeros();
            }
        }
        self.ranges.clear();
        let mut j = 0;
        while j < self.busy.len() {
            if self.busy[j] {
                let start = j;
                while j < self.busy.len() && self.busy[j] {
                    j += 1;
                }
                self.ranges.push(start..j);
            } else {
                j += 1;
            }
        }
    }

    /// Bend pairs `(j, j + 1)` touching busy segments, run by run.
    fn busy_pairs(&self) -> impl Iterator<Item = usize> + '_ {
        let last_pair = self.q.len().saturating_sub(1);
        self.ranges
            .iter()
            .flat_map(move |r| r.start.saturating_sub(1)..r.end.min(last_pair))
    }

    /// Whether node `k` is the plug's attachment (moved through the plug).
    #[inline]
    pub fn is_plug_node(&self, k: usize) -> bool {
        k + 1 == self.x.len() && self.plug.is_some()
    }

    #[inline]
    /// Inverse mass of node `k` as a free particle, 1/kg.
    pub fn base_inv_mass(&self, k: usize) -> f64 {
        if k == 0 || k + 1 == self.x.len() {
            self.end_inv_mass
        } else {
            self.node_inv_mass
        }
    }

    /// Node `k`'s inverse mass for this substep if it is the same along every
    /// direction and the node is moved directly (free or fixed, not the plug's
    /// node, not sliding in a plane).
    #[inline]
    pub(crate) fn plain_inv_mass(&self, k: usize) -> Option<f64> {
        self.node_plain[k].then(|| self.node_w[k])
    }

    /// Generalised inverse mass of node `k` along unit `n`.
    #[inline(always)]
    pub fn inv_mass_along(&self, k: usize, n: &Vector3<f64>) -> f64 {
        if self.node_plain[k] {
            return self.node_w[k];
        }
        self.inv_mass_along_special(k, n)
    }

    #[inline(never)]
    fn inv_mass_along_special(&self, k: usize, n: &Vector3<f64>) -> f64 {
        if self.is_plug_node(k) {
            return match &self.plug {
                Some(p) => p.inv_mass_at(&self.x[k], n),
                None => 0.0,
            };
        }
        match self.mobility[k] {
            Mobility::Free => self.base_inv_mass(k),
            Mobility::Fixed => 0.0,
            Mobility::Plane(m) => {
                let d = n.dot(&m);
                self.base_inv_mass(k) * (1.0 - d * d).max(0.0)
            }
        }
    }

    /// Node `k`'s inverse mass matrix applied to `v`.
    #[inline(always)]
    fn inv_mass_mul(&self, k: usize, v: &Vector3<f64>) -> Vector3<f64> {
        if self.node_plain[k] {
            return v * self.node_w[k];
        }
        self.inv_mass_mul_special(k, v)
    }

    #[inline(never)]
    fn inv_mass_mul_special(&self, k: usize, v: &Vector3<f64>) -> Vector3<f64> {
        if self.is_plug_node(k) {
            return match &self.plug {
                Some(p) if p.awake => {
                    let r = self.x[k] - p.com;
                    v * p.inv_mass - r.cross(&p.inv_inertia_mul(&r.cross(v)))
                }
                _ => Vector3::zeros(),
            };
        }
        match self.mobility[k] {
            Mobility::Free => v * self.base_inv_mass(k),
            Mobility::Fixed => Vector3::zeros(),
            Mobility::Plane(m) => (v - m * v.dot(&m)) * self.base_inv_mass(k),
        }
    }

    /// Applies the positional impulse `p` (kg m) to node `k`, recording what a
    /// fixed node (or a plane node's normal direction) does not take.
    #[inline(always)]
    pub fn apply(&mut self, k: usize, p: &Vector3<f64>) {
        if self.node_plain[k] {
            let w = self.node_w[k];
            if w > 0.0 {
                self.x[k] += p * w;
            } else {
                self.reaction[k] += p;
            }
            return;
        }
        self.apply_special(k, p);
    }

    /// [`Cable::apply`] for the plug's node and nodes sliding in a plane.
    #[inline(never)]
    fn apply_special(&mut self, k: usize, p: &Vector3<f64>) {
        if self.is_plug_node(k) {
            if let Some(plug) = &mut self.plug {
                if plug.awake {
                    let at = self.x[k];
                    plug.apply_at(&at, p);
                    self.x[k] = plug.attach();
                } else {
                    self.reaction[k] += p;
                }
            }
            return;
        }
        match self.mobility[k] {
            Mobility::Free => {
                let w = self.base_inv_mass(k);
                self.x[k] += p * w;
            }
            Mobility::Fixed => self.reaction[k] += p,
            Mobility::Plane(m) => {
                let w = self.base_inv_mass(k);
                let pn = m * p.dot(&m);
                self.reaction[k] += pn;
                self.x[k] += (p - pn) * w;
            }
        }
    }

    /// A held node outside the busy runs that its owner is about to move this
    /// substep (the grip, a holder): its start-of-substep state is taken now.
    /// Call before [`Cable::predict`].
    pub fn owner_moves(&mut self, k: usize) {
        self.x_prev[k] = self.x[k];
        self.reaction[k] = Vector3::zeros();
    }

    /// Predicts positions and orientations for a substep of `h` seconds under
    /// `gravity`; fixed nodes stay (their owner moves them). Only the busy runs
    /// take part: their start-of-substep state is stored and their reactions
    /// cleared.
    pub fn predict(&mut self, h: f64, gravity: &Vector3<f64>, damping_per_s: f64) {
        let keep = 1.0 / (1.0 + damping_per_s * h);
        let n = self.x.len();
        let ranges = std::mem::take(&mut self.ranges);
        for r in &ranges {
            let nodes = r.start..r.end + 1;
            self.x_prev[nodes.clone()].copy_from_slice(&self.x[nodes.clone()]);
            self.reaction[nodes].fill(Vector3::zeros());
            self.q_prev[r.clone()].copy_from_slice(&self.q[r.clone()]);
        }
        if self.plug.is_some() {
            self.reaction[n - 1] = Vector3::zeros();
        }
        let dv = gravity * h;
        for r in &ranges {
            let nodes = r.start..r.end + 1;
            let plain = &self.node_plain[nodes.clone()];
            let node_w = &self.node_w[nodes.clone()];
            for (((x, v), plain), w) in self.x[nodes.clone()]
                .iter_mut()
                .zip(&mut self.v[nodes.clone()])
                .zip(plain)
                .zip(node_w)
            {
                if *plain {
                    if *w > 0.0 {
                        *v = (*v + dv) * keep;
                        *x += *v * h;
                    } else {
                        *v = Vector3::zeros();
                    }
                }
            }
            for k in nodes {
                if self.node_plain[k] || self.is_plug_node(k) {
                    continue;
                }
                match self.mobility[k] {
                    Mobility::Fixed => self.v[k] = Vector3::zeros(),
                    Mobility::Free => {
                        self.v[k] = (self.v[k] + dv) * keep;
                        self.x[k] += self.v[k] * h;
                    }
                    Mobility::Plane(m) => {
                        let v = (self.v[k] + dv) * keep;
                        self.v[k] = v - m * v.dot(&m);
                        self.x[k] += self.v[k] * h;
                    }
                }
            }
            for ((q, omega), fixed) in self.q[r.clone()]
                .iter_mut()
                .zip(&mut self.omega[r.clone()])
                .zip(&self.q_fixed[r.clone()])
            {
                if *fixed {
                    *omega = Vector3::zeros();
                    continue;
                }
                *omega *= keep;
                *q = rotate_by(q, &(*omega * h));
            }
        }
        self.ranges = ranges;
        if let Some(p) = &mut self.plug {
            p.com_prev = p.com;
            p.rot_prev = p.rot;
            if p.awake {
                p.vel = (p.vel + gravity * h) * keep;
                // Gyroscopic term of the rigid body, explicit.
                let local_w = p.rot.inverse_transform_vector(&p.omega);
                let l = local_w.component_mul(&p.inertia_body);
                let torque = -local_w.cross(&l);
                let local_w = local_w + torque.component_mul(&p.inv_inertia_body) * h;
                p.omega = p.rot * local_w * keep;
                p.com += p.vel * h;
                let w = p.omega * h;
                p.rot = rotate_by(&p.rot, &w);
            }
            let k = n - 1;
            self.x[k] = p.attach();
        }
    }

    /// Updates velocities from the substep's motion and stores the damping reference.
    pub fn update_velocities(&mut self, h: f64) {
        let inv_h = 1.0 / h;
        let ranges = std::mem::take(&mut self.ranges);
        for r in &ranges {
            let nodes = r.start..r.end + 1;
            let x = &self.x[nodes.clone()];
            let x_prev = &self.x_prev[nodes.clone()];
            let mobility = &self.mobility[nodes.clone()];
            let plain = &self.node_plain[nodes.clone()];
            let node_w = &self.node_w[nodes.clone()];
            for (i, v) in self.v[nodes].iter_mut().enumerate() {
                let held = if plain[i] {
                    node_w[i] <= 0.0
                } else {
                    matches!(mobility[i], Mobility::Fixed)
                };
                *v = if held {
                    Vector3::zeros()
                } else {
                    (x[i] - x_prev[i]) * inv_h
                };
            }
            let q_prev = &self.q_prev[r.clone()];
            let q_fixed = &self.q_fixed[r.clone()];
            for (omega, ((q, q_prev), fixed)) in self.omega[r.clone()]
                .iter_mut()
                .zip(self.q[r.clone()].iter_mut().zip(q_prev).zip(q_fixed))
            {
                *omega = if *fixed {
                    Vector3::zeros()
                } else {
                    *q = renormalised(q.into_inner());
                    angular_velocity_with(q_prev, q, 2.0 * inv_h)
                };
            }
        }
        self.ranges = ranges;
        if let Some(p) = &mut self.plug {
            if p.awake {
                p.rot = UnitQuaternion::new_normalize(p.rot.into_inner());
                p.vel = (p.com - p.com_prev) * inv_h;
                p.omega = angular_velocity(&p.rot_prev, &p.rot, h);
            } else {
                p.vel = Vector3::zeros();
                p.omega = Vector3::zeros();
            }
        }
        self.damp_bending(h);
    }

    /// Plastic flow of the cable's set: where the elastic rotation between two
    /// frames exceeds the yield, the rest rotation follows it so that exactly the
    /// yield remains (perfect plasticity, return mapping). Called once a step.
    pub fn plastic_flow(&mut self) {
        let y = self.yield_rotation_rad;
        let pairs: Vec<usize> = self.busy_pairs().collect();
        for j in pairs {
            let elastic = darboux(&self.q[j], &self.q[j + 1]) - self.rest_darboux[j];
            let m = elastic.norm();
            if m > y {
                self.rest_darboux[j] += elastic * ((m - y) / m);
            }
        }
    }

    /// Velocity-level Rayleigh damping of bend and twist. Bending: the rate at
    /// which neighbouring segments turn against each other, measured from the node
    /// velocities, meets a viscous torque `beta * EI / l`, applied implicitly as
    /// node impulses; twist: the relative spin of neighbouring frames about d3
    /// meets `beta * GJ / l`. Nothing moves at rest, so every static equilibrium
    /// stays where it is.
    fn damp_bending(&mut self, h: f64) {
        let l = self.params.segment_length_m;
        let beta = self.params.bend_damping_s;
        if beta <= 0.0 {
            return;
        }
        let c_bend = beta * self.params.bending_stiffness_nm2 / l;
        let c_twist = beta * self.params.torsional_stiffness_nm2 / l;
        let inv_l = 1.0 / l;
        let inv_l2 = inv_l * inv_l;
        // Impulses move free nodes that are not the plug's (`w_of`).
        let seg_inv_inertia = self.seg_inv_inertia;
        // Three free inner nodes and two free frames: the usual case, its
        // factors computed once.
        let inner = self.node_inv_mass;
        let bend_common = -c_bend * h / (1.0 + c_bend * h * 6.0 * inner * inv_l2);
        let q_common = 2.0 * self.seg_inv_inertia;
        let twist_common = c_twist * h / (1.0 + c_twist * h * q_common);
        let turn_common = c_bend * h / (1.0 + c_bend * h * q_common);
        let ranges = std::mem::take(&mut self.ranges);
        let last_pair = self.q.len().saturating_sub(1);
        for r in &ranges {
            let pairs = r.start.saturating_sub(1)..r.end.min(last_pair);
            if pairs.is_empty() {
                continue;
            }
            // Pair i joins segments p + i and p + i + 1 over nodes p + i ..= p + i + 2.
            let p = pairs.start;
            let count = pairs.len();
            let x = &self.x[p..p + count + 2];
            let v = &mut self.v[p..p + count + 2];
            let plain = &self.node_plain[p..p + count + 2];
            let node_w = &self.node_w[p..p + count + 2];
            let q = &self.q[p..p + count + 1];
            let q_fixed = &self.q_fixed[p..p + count + 1];
            let omega = &mut self.omega[p..p + count + 1];
            let w_of = |i: usize| if plain[i] { node_w[i] } else { 0.0 };
            let seg_w = |i: usize| if q_fixed[i] { 0.0 } else { seg_inv_inertia };
            // Three colours: pairs i and i + 3 share no node and no frame.
            for colour in 0..3 {
                for i in (colour..count).step_by(3) {
                    let (w0, w1, w2) = (w_of(i), w_of(i + 1), w_of(i + 2));
                    let wsum = (w0 + 4.0 * w1 + w2) * inv_l2;
                    if w0 == inner && w1 == inner && w2 == inner {
                        // Three free inner nodes: on scalars.
                        let k = bend_common * inv_l2 * inv_l2 * inner;
                        let (xa, xb, xc) = (&x[i], &x[i + 1], &x[i + 2]);
                        let (ax, ay, az) = (xb.x - xa.x, xb.y - xa.y, xb.z - xa.z);
                        let (bx, by, bz) = (xc.x - xb.x, xc.y - xb.y, xc.z - xb.z);
                        let (va, vb, vc) = (v[i], v[i + 1], v[i + 2]);
                        let (dax, day, daz) = (vb.x - va.x, vb.y - va.y, vb.z - va.z);
                        let (dbx, dby, dbz) = (vc.x - vb.x, vc.y - vb.y, vc.z - vb.z);
                        // Torque impulse / k = b x dvb - a x dva.
                        let tx = (by * dbz - bz * dby) - (ay * daz - az * day);
                        let ty = (bz * dbx - bx * dbz) - (az * dax - ax * daz);
                        let tz = (bx * dby - by * dbx) - (ax * day - ay * dax);
                        // Node impulses (t x a, t x b) times k.
                        let uax = (ty * az - tz * ay) * k;
                        let uay = (tz * ax - tx * az) * k;
                        let uaz = (tx * ay - ty * ax) * k;
                        let ubx = (ty * bz - tz * by) * k;
                        let uby = (tz * bx - tx * bz) * k;
                        let ubz = (tx * by - ty * bx) * k;
                        v[i] = Vector3::new(va.x + uax, va.y + uay, va.z + uaz);
                        v[i + 1] =
                            Vector3::new(vb.x - uax - ubx, vb.y - uay - uby, vb.z - uaz - ubz);
                        v[i + 2] = Vector3::new(vc.x + ubx, vc.y + uby, vc.z + ubz);
                    } else if wsum > 0.0 {
                        let factor = if w0 == inner && w1 == inner && w2 == inner {
                            bend_common
                        } else {
                            -c_bend * h / (1.0 + c_bend * h * wsum)
                        };
                        let ea = (x[i + 1] - x[i]) * inv_l;
                        let eb = (x[i + 2] - x[i + 1]) * inv_l;
                        let wa = ea.cross(&(v[i + 1] - v[i]));
                        let wb = eb.cross(&(v[i + 2] - v[i + 1]));
                        let torque_impulse = (wb - wa) * (factor * inv_l);
                        let ua = torque_impulse.cross(&ea) * inv_l;
                        let ub = torque_impulse.cross(&eb) * inv_l;
                        v[i] += ua * w0;
                        v[i + 1] -= (ua + ub) * w1;
                        v[i + 2] += ub * w2;
                    }
                    let (qa, qb) = (seg_w(i), seg_w(i + 1));
                    let qsum = qa + qb;
                    if qsum == q_common {
                        // Two free frames: on scalars.
                        let d3 = tangent_of(&q[i]);
                        let (oa, ob) = (omega[i], omega[i + 1]);
                        let (dx, dy, dz) = (ob.x - oa.x, ob.y - oa.y, ob.z - oa.z);
                        let along =
                            (dx * d3.x + dy * d3.y + dz * d3.z) * (twist_common - turn_common);
                        let ix = dx * turn_common + d3.x * along;
                        let iy = dy * turn_common + d3.y * along;
                        let iz = dz * turn_common + d3.z * along;
                        let k = seg_inv_inertia;
                        omega[i] = Vector3::new(oa.x + ix * k, oa.y + iy * k, oa.z + iz * k);
                        omega[i + 1] = Vector3::new(ob.x - ix * k, ob.y - iy * k, ob.z - iz * k);
                    } else if qsum > 0.0 {
                        let (twist, turn_f) = if qsum == q_common {
                            (twist_common, turn_common)
                        } else {
                            (
                                c_twist * h / (1.0 + c_twist * h * qsum),
                                c_bend * h / (1.0 + c_bend * h * qsum),
                            )
                        };
                        let d3 = tangent_of(&q[i]);
                        let dw = omega[i + 1] - omega[i];
                        let spin = d3 * dw.dot(&d3);
                        let turn = dw - spin;
                        let impulse = spin * twist + turn * turn_f;
                        omega[i] += impulse * qa;
                        omega[i + 1] -= impulse * qb;
                    }
                }
            }
        }
        self.ranges = ranges;
    }

    #[inline]
    fn seg_w(&self, j: usize) -> f64 {
        if self.q_fixed[j] {
            0.0
        } else {
            self.seg_inv_inertia
        }
    }

    /// Projects every shear constraint once (Gauss-Seidel, zero compliance).
    pub fn solve_shear(&mut self) {
        let l = self.params.segment_length_m;
        let ranges = std::mem::take(&mut self.ranges);
        // Both nodes inner and free, the frame free: the usual case.
        let common_inv = 1.0 / (2.0 * self.node_inv_mass + self.seg_inv_inertia * l * l);
        for r in &ranges {
            // The plug's node (or a held end) may end a run: its segment is
            // projected on its own after the plain ones.
            let skip_first = usize::from(!self.node_plain[r.start]);
            let skip_last = usize::from(!self.node_plain[r.end]);
            let inner = r.start + skip_first..r.end - skip_last.min(r.len());
            let inner_plain = !inner.is_empty()
                && self.node_plain[inner.start..inner.end + 1]
                    .iter()
                    .all(|plain| *plain);
            if !inner_plain {
                // Even segments, then odd ones: segments of one colour share no node.
                for colour in 0..2 {
                    for j in (r.start + colour..r.end).step_by(2) {
                        self.project_shear(j, l, common_inv);
                    }
                }
                continue;
            }
            self.shear_plain(inner.clone(), l, common_inv);
            if skip_first == 1 {
                self.project_shear(r.start, l, common_inv);
            }
            if skip_last == 1 && inner.end < r.end {
                self.project_shear(r.end - 1, l, common_inv);
            }
        }
        self.ranges = ranges;
    }

    /// [`Cable::project_shear`]'s first branch over the segments `r`, every
    /// node of which is plain, on slices (even segments, then odd ones).
    fn shear_plain(&mut self, r: std::ops::Range<usize>, l: f64, common_inv: f64) {
        let inner = self.node_inv_mass;
        let seg_inv_inertia = self.seg_inv_inertia;
        {
            let nodes = r.start..r.end + 1;
            let x = &mut self.x[nodes.clone()];
            let reaction = &mut self.reaction[nodes.clone()];
            let w = &self.node_w[nodes];
            let q = &mut self.q[r.clone()];
            let q_fixed = &self.q_fixed[r.clone()];
            for colour in 0..2 {
                for i in (colour..q.len()).step_by(2) {
                    let wq = if q_fixed[i] { 0.0 } else { seg_inv_inertia };
                    let d3 = tangent_of(&q[i]);
                    let e = x[i + 1] - x[i];
                    let cp = e - d3 * e.dot(&d3);
                    if cp.norm_squared() < 1e-26 {
                        continue;
                    }
                    let (wa, wb) = (w[i], w[i + 1]);
                    let wsum = wa + wb + wq * l * l;
                    if wsum <= 0.0 {
                        continue;
                    }
                    let inv = if wa == inner && wb == inner && wq > 0.0 {
                        common_inv
                    } else {
                        1.0 / wsum
                    };
                    let p = cp * -inv;
                    if wb > 0.0 {
                        x[i + 1] += p * wb;
                    } else {
                        reaction[i + 1] += p;
                    }
                    if wa > 0.0 {
                        x[i] -= p * wa;
                    } else {
                        reaction[i] -= p;
                    }
                    if wq > 0.0 {
                        q[i] = rotate_by(&q[i], &(d3.cross(&cp) * (wq * l * inv)));
                    }
                }
            }
        }
    }

    #[inline]
    fn project_shear(&mut self, j: usize, l: f64, common_inv: f64) {
        let wq = self.seg_w(j);
        let d3 = tangent_of(&self.q[j]);
        let e = self.x[j + 1] - self.x[j];
        let cp = e - d3 * e.dot(&d3);
        let mag2 = cp.norm_squared();
        if mag2 < 1e-26 {
            return;
        }
        if self.node_plain[j] && self.node_plain[j + 1] {
            // Inverse masses independent of the direction: p = -cp / wsum, no
            // normalisation needed.
            let (wa, wb) = (self.node_w[j], self.node_w[j + 1]);
            let wsum = wa + wb + wq * l * l;
            if wsum <= 0.0 {
                return;
            }
            let inv = if wa == self.node_inv_mass && wb == wa && wq > 0.0 {
                common_inv
            } else {
                1.0 / wsum
            };
            let p = cp * -inv;
            self.apply(j + 1, &p);
            self.apply(j, &(-p));
            if wq > 0.0 {
                let dtheta = d3.cross(&cp) * (wq * l * inv);
                self.q[j] = rotate_by(&self.q[j], &dtheta);
            }
            return;
        }
        {
            let mag = mag2.sqrt();
            let u = cp / mag;
            let wsum = self.inv_mass_along(j, &u) + self.inv_mass_along(j + 1, &u) + wq * l * l;
            if wsum <= 0.0 {
                // Both nodes and the frame held: record the reaction only.
                return;
            }
            let dl = -mag / wsum;
            let p = u * dl;
            self.apply(j + 1, &p);
            self.apply(j, &(-p));
            if wq > 0.0 {
                let dtheta = d3.cross(&u) * (-wq * l * dl);
                self.q[j] = rotate_by(&self.q[j], &dtheta);
            }
        }
    }

    /// Projects every bend-twist constraint once (Gauss-Seidel), including the
    /// clamp and the plug joint. `h` is the substep.
    pub fn solve_bend_twist(&mut self, h: f64) {
        let l = self.params.segment_length_m;
        let ei = self.params.bending_stiffness_nm2;
        let gj = self.params.torsional_stiffness_nm2;
        let alpha = Vector3::new(l / ei, l / ei, l / gj);
        let h2 = h * h;
        let n_seg = self.q.len();
        // Two free frames: the usual case, its denominators computed once.
        let common_w = 2.0 * self.seg_inv_inertia;
        let common_inv = (alpha / h2).map(|a| 1.0 / (common_w + a));
        if let Some(clamp) = self.clamp_frame {
            let w1 = self.seg_w(0);
            if w1 > 0.0 {
                // The clamp holds the cable up to node 0: this joint bends over
                // half a segment, so half the compliance.
                let c = darboux(&clamp, &self.q[0]);
                let dl = bend_multiplier(&c, &(alpha * 0.5), h2, w1);
                let dtheta = clamp * dl * w1;
                self.q[0] = rotate_by(&self.q[0], &dtheta);
            }
        }
        let ranges = std::mem::take(&mut self.ranges);
        let last_pair = n_seg.saturating_sub(1);
        for r in &ranges {
            let pairs = r.start.saturating_sub(1)..r.end.min(last_pair);
            // Even pairs, then odd ones: pairs of one colour share no frame, so
            // their projections do not wait on each other.
            if pairs.is_empty() {
                continue;
            }
            // Pair i joins frames i and i + 1 of these slices.
            let q = &mut self.q[pairs.start..pairs.end + 1];
            let q_fixed = &self.q_fixed[pairs.start..pairs.end + 1];
            let rest = &self.rest_darboux[pairs.clone()];
            let seg_inv_inertia = self.seg_inv_inertia;
            let seg_w = |i: usize| if q_fixed[i] { 0.0 } else { seg_inv_inertia };
            for colour in 0..2 {
                for i in (colour..rest.len()).step_by(2) {
                    let (wa, wb) = (seg_w(i), seg_w(i + 1));
                    let wsum = wa + wb;
                    if wsum <= 0.0 {
                        continue;
                    }
                    if wsum == common_w {
                        let (a, b) = free_pair_projection(
                            &q[i],
                            &q[i + 1],
                            &rest[i],
                            &common_inv,
                            seg_inv_inertia,
                        );
                        q[i] = a;
                        q[i + 1] = b;
                        continue;
                    }
                    let (qa, qb) = (q[i], q[i + 1]);
                    // r = qa^-1 qb; the Darboux vector is 2 Im(r), sign-fixed.
                    let rel = qa.quaternion().conjugate() * qb.quaternion();
                    let sign = if rel.w < 0.0 { -2.0 } else { 2.0 };
                    let c = rel.imag() * sign - rest[i];
                    let dl = if wsum == common_w {
                        -c.component_mul(&common_inv)
                    } else {
                        bend_multiplier(&c, &alpha, h2, wsum)
                    };
                    // The turn `qa dl` (dl in frame a) in world terms, applied
                    // as quaternion increments: qa += -wa/2 qa dl and
                    // qb += wb/2 qa dl r, which is (qa dl qa^-1) qb.
                    let u = qa.quaternion() * nalgebra::Quaternion::from_imag(dl);
                    if wa > 0.0 {
                        q[i] = renormalised(qa.into_inner() + u * (-0.5 * wa));
                    }
                    if wb > 0.0 {
                        q[i + 1] = renormalised(qb.into_inner() + (u * rel) * (0.5 * wb));
                    }
                }
            }
        }
        self.ranges = ranges;
        if n_seg > 0 {
            let last = n_seg - 1;
            let wa = self.seg_w(last);
            if let Some(p) = &mut self.plug {
                let joint_k = spec::sim_model::PLUG_JOINT_STIFFNESS_NM_PER_RAD;
                let a = Vector3::repeat(1.0 / joint_k);
                let target = p.rot * p.joint_rest.inverse();
                let c = darboux(&self.q[last], &target);
                // Per axis of the last frame: the plug's inverse inertia about it.
                let mut dl = Vector3::zeros();
                for axis in 0..3 {
                    let a_world = self.q[last] * Vector3::ith(axis, 1.0);
                    let wp = if p.awake {
                        a_world.dot(&p.inv_inertia_mul(&a_world))
                    } else {
                        0.0
                    };
                    let wsum = wa + wp;
                    if wsum <= 0.0 {
                        continue;
                    }
                    dl[axis] = -c[axis] / (wsum + a[axis] / h2);
                }
                let dl_world = self.q[last] * dl;
                if wa > 0.0 {
                    self.q[last] = rotate_by(&self.q[last], &(-dl_world * wa));
                }
                if p.awake {
                    let dtheta = p.inv_inertia_mul(&dl_world);
                    p.rotate(&dtheta);
                    self.x[n_seg] = p.attach();
                }
            }
        }
    }

    /// One Newton step of every stretch constraint at once: a tridiagonal solve
    /// along the chain (Thomas algorithm). Chains split at fixed nodes.
    pub fn solve_stretch(&mut self, h: f64) {
        let n_seg = self.q.len();
        let l = self.params.segment_length_m;
        let alpha_t = l / self.params.axial_stiffness_n / (h * h);
        let mut s = std::mem::take(&mut self.stretch_scratch);
        s.n.resize(n_seg, Vector3::zeros());
        s.c.resize(n_seg, 0.0);
        s.diag.resize(n_seg, 0.0);
        s.upper.resize(n_seg, 0.0);
        s.rhs.resize(n_seg, 0.0);
        s.active.resize(n_seg, false);
        let ranges = std::mem::take(&mut self.ranges);
        for r in &ranges {
            if r.is_empty() {
                continue;
            }
            // Plain nodes, perhaps ending at the plug's node (its inverse mass a
            // matrix at the attachment).
            let plug_end = self.is_plug_node(r.end);
            let body = r.start..r.end + usize::from(!plug_end);
            if self.node_plain[body].iter().all(|plain| *plain) {
                let end_w = plug_end.then(|| self.plug_inv_mass_matrix());
                if let Some(p) = self.solve_stretch_plain(r.clone(), alpha_t, &mut s, end_w) {
                    self.apply(r.end, &p);
                }
                continue;
            }
            let unit = |c: &Cable, j: usize| {
                let e = c.x[j + 1] - c.x[j];
                let len = e.norm();
                let n = if len > 1e-13 {
                    e / len
                } else {
                    tangent_of(&c.q[j])
                };
                (n, len - l)
            };
            (s.n[r.start], s.c[r.start]) = unit(self, r.start);
            // Forward elimination, each segment's direction computed one ahead
            // (off the elimination's chain of dependences).
            let mut prev_active = false;
            for j in r.clone() {
                if j + 1 < r.end {
                    (s.n[j + 1], s.c[j + 1]) = unit(self, j + 1);
                }
                let nj = s.n[j];
                let wa_n = self.inv_mass_mul(j, &nj);
                let wb_n = self.inv_mass_mul(j + 1, &nj);
                let mut diag = nj.dot(&wa_n) + nj.dot(&wb_n);
                let active = diag > 0.0;
                s.active[j] = active;
                if !active {
                    s.diag[j] = 1.0;
                    s.upper[j] = 0.0;
                    s.rhs[j] = 0.0;
                    prev_active = false;
                    continue;
                }
                diag += alpha_t;
                let mut rhs = -s.c[j];
                if j > r.start && prev_active {
                    // Coupling with j - 1 through node j (`diag` holds the
                    // reciprocal of the eliminated pivot).
                    let lower = -s.n[j - 1].dot(&wa_n);
                    let m = lower * s.diag[j - 1];
                    diag -= m * s.upper[j - 1];
                    rhs -= m * s.rhs[j - 1];
                }
                let upper = if j + 1 < r.end {
                    -s.n[j + 1].dot(&wb_n)
                } else {
                    0.0
                };
                s.diag[j] = 1.0 / diag;
                s.upper[j] = upper;
                s.rhs[j] = rhs;
                prev_active = true;
            }
            // Back substitution (rhs becomes the multiplier), and as soon as
            // both multipliers beside node j + 1 are known, its impulse
            // n[j] dl[j] - n[j+1] dl[j+1].
            for j in r.clone().rev() {
                if s.active[j] {
                    let next = if j + 1 < r.end && s.active[j + 1] {
                        s.upper[j] * s.rhs[j + 1]
                    } else {
                        0.0
                    };
                    s.rhs[j] = (s.rhs[j] - next) * s.diag[j];
                } else {
                    s.rhs[j] = 0.0;
                }
                let after = j + 1 < r.end && s.active[j + 1];
                if s.active[j] || after {
                    let mut p = Vector3::zeros();
                    if s.active[j] {
                        p += s.n[j] * s.rhs[j];
                    }
                    if after {
                        p -= s.n[j + 1] * s.rhs[j + 1];
                    }
                    self.apply(j + 1, &p);
                }
            }
            if s.active[r.start] {
                let p = -s.n[r.start] * s.rhs[r.start];
                self.apply(r.start, &p);
            }
        }
        self.ranges = ranges;
        self.stretch_scratch = s;
    }
}

/// One bend-twist projection of two free frames `a`, `b` (each of inverse
/// inertia `w`) with the rest Darboux vector `rest` and the per-axis factors
/// `inv = 1 / (2 w + alpha / h^2)`: the general projection of
/// [`Cable::solve_bend_twist`] written out on scalars for its most common case.
#[inline(always)]
fn free_pair_projection(
    a: &UnitQuaternion<f64>,
    b: &UnitQuaternion<f64>,
    rest: &Vector3<f64>,
    inv: &Vector3<f64>,
    w: f64,
) -> (UnitQuaternion<f64>, UnitQuaternion<f64>) {
    let (ax, ay, az, aw) = (a.i, a.j, a.k, a.w);
    let (bx, by, bz, bw) = (b.i, b.j, b.k, b.w);
    // r = conj(a) b.
    let rw = aw * bw + ax * bx + ay * by + az * bz;
    let rx = aw * bx - bw * ax - (ay * bz - az * by);
    let ry = aw * by - bw * ay - (az * bx - ax * bz);
    let rz = aw * bz - bw * az - (ax * by - ay * bx);
    let sign = if rw < 0.0 { -2.0 } else { 2.0 };
    // The multiplier, in frame a.
    let dx = -(rx * sign - rest.x) * inv.x;
    let dy = -(ry * sign - rest.y) * inv.y;
    let dz = -(rz * sign - rest.z) * inv.z;
    // u = a (0, d).
    let uw = -(ax * dx + ay * dy + az * dz);
    let ux = aw * dx + (ay * dz - az * dy);
    let uy = aw * dy + (az * dx - ax * dz);
    let uz = aw * dz + (ax * dy - ay * dx);
    // v = u r.
    let vw = uw * rw - (ux * rx + uy * ry + uz * rz);
    let vx = uw * rx + rw * ux + (uy * rz - uz * ry);
    let vy = uw * ry + rw * uy + (uz * rx - ux * rz);
    let vz = uw * rz + rw * uz + (ux * ry - uy * rx);
    let ka = -0.5 * w;
    let kb = 0.5 * w;
    let new_a = nalgebra::Quaternion::new(aw + ka * uw, ax + ka * ux, ay + ka * uy, az + ka * uz);
    let new_b = nalgebra::Quaternion::new(bw + kb * vw, bx + kb * vx, by + kb * vy, bz + kb * vz);
    (renormalised(new_a), renormalised(new_b))
}

impl Cable {
    /// The plug's generalised inverse mass at its attachment, as a matrix
    /// (zero while it sleeps).
    fn plug_inv_mass_matrix(&self) -> Matrix3<f64> {
        match &self.plug {
            Some(p) if p.awake => {
                let k = self.x.len() - 1;
                let r = (self.x[k] - p.com).cross_matrix();
                Matrix3::identity() * p.inv_mass - r * p.inv_inertia_world() * r
            }
            _ => Matrix3::zeros(),
        }
    }

    /// [`Cable::solve_stretch`] on the run `r` whose nodes are all plain but
    /// perhaps the last, whose inverse mass is then `end_w` and whose impulse is
    /// returned instead of applied: the same elimination, on slices, with each
    /// other inverse mass a scalar.
    fn solve_stretch_plain(
        &mut self,
        r: std::ops::Range<usize>,
        alpha_t: f64,
        s: &mut StretchScratch,
        end_w: Option<Matrix3<f64>>,
    ) -> Option<Vector3<f64>> {
        let l = self.params.segment_length_m;
        let m = r.len();
        let nodes = r.start..r.end + 1;
        let x = &mut self.x[nodes.clone()];
        let reaction = &mut self.reaction[nodes.clone()];
        let w = &self.node_w[nodes];
        let q = &self.q[r.clone()];
        let n = &mut s.n[r.clone()];
        let c = &mut s.c[r.clone()];
        let diag = &mut s.diag[r.clone()];
        let upper = &mut s.upper[r.clone()];
        let rhs = &mut s.rhs[r.clone()];
        let active = &mut s.active[r];
        let unit = |x: &[Vector3<f64>], i: usize| {
            let e = x[i + 1] - x[i];
            let len = e.norm();
            let n = if len > 1e-13 {
                e / len
            } else {
                tangent_of(&q[i])
            };
            (n, len - l)
        };
        (n[0], c[0]) = unit(x, 0);
        let mut prev_active = false;
        for i in 0..m {
            if i + 1 < m {
                (n[i + 1], c[i + 1]) = unit(x, i + 1);
            }
            let ni = n[i];
            let wa_n = ni * w[i];
            let wb_n = match &end_w {
                Some(matrix) if i + 1 == m => matrix * ni,
                _ => ni * w[i + 1],
            };
            let mut d = ni.dot(&wa_n) + ni.dot(&wb_n);
            active[i] = d > 0.0;
            if !active[i] {
                diag[i] = 1.0;
                upper[i] = 0.0;
                rhs[i] = 0.0;
                prev_active = false;
                continue;
            }
            d += alpha_t;
            let mut b = -c[i];
            if i > 0 && prev_active {
                let lower = -n[i - 1].dot(&wa_n);
                let f = lower * diag[i - 1];
                d -= f * upper[i - 1];
                b -= f * rhs[i - 1];
            }
            upper[i] = if i + 1 < m { -n[i + 1].dot(&wb_n) } else { 0.0 };
            diag[i] = 1.0 / d;
            rhs[i] = b;
            prev_active = true;
        }
        let mut end_impulse = None;
        let mut apply = |k: usize, p: Vector3<f64>| {
            if k == m && end_w.is_some() {
                end_impulse = Some(p);
            } else if w[k] > 0.0 {
                x[k] += p * w[k];
            } else {
                reaction[k] += p;
            }
        };
        for i in (0..m).rev() {
            if active[i] {
                let next = if i + 1 < m && active[i + 1] {
                    upper[i] * rhs[i + 1]
                } else {
                    0.0
                };
                rhs[i] = (rhs[i] - next) * diag[i];
            } else {
                rhs[i] = 0.0;
            }
            let after = i + 1 < m && active[i + 1];
            if active[i] || after {
                let mut p = Vector3::zeros();
                if active[i] {
                    p += n[i] * rhs[i];
                }
                if after {
                    p -= n[i + 1] * rhs[i + 1];
                }
                apply(i + 1, p);
            }
        }
        if active[0] {
            apply(0, -n[0] * rhs[0]);
        }
        end_impulse
    }
}

#[inline]
fn bend_multiplier(c: &Vector3<f64>, alpha: &Vector3<f64>, h2: f64, wsum: f64) -> Vector3<f64> {
    Vector3::new(
        -c.x / (wsum + alpha.x / h2),
        -c.y / (wsum + alpha.y / h2),
        -c.z / (wsum + alpha.z / h2),
    )
}
