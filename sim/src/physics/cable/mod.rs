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
//!
//! The parts: [`rotation`] (quaternion helpers and the inertia floor),
//! [`integrate`] (prediction, velocities, damping), [`shear_bend`] (shear and
//! bend-twist projections), [`stretch`] (the direct stretch solve) and
//! [`plasticity`] (the elastic-plastic set).

use nalgebra::{Matrix3, Point3, UnitQuaternion, Vector3};

use cablebt_core::spec;

use super::plug::Plug;

pub mod integrate;
pub mod plasticity;
pub mod rotation;
pub mod shear_bend;
pub mod stretch;

pub use plasticity::Plasticity;
pub use rotation::{
    DESIGN_SUBSTEP_S, INERTIA_FLOOR_RATIO, angular_velocity, darboux, renormalised, rotate_by,
    rotational_inertia_floor, tangent_of,
};
use stretch::StretchScratch;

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
    /// Curvature beyond which a bend takes a permanent set, 1/m (the trial's
    /// draw; twist yields at [`spec::sim_model::CABLE_TWIST_YIELD_OVER_BEND`]
    /// times it).
    pub yield_curvature_per_m: f64,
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
            yield_curvature_per_m: spec::cable::YIELD_CURVATURE_NOMINAL_PER_M,
        }
    }

    /// These parameters with the yield curvature `per_m` (the trial's draw), 1/m.
    pub fn with_yield_curvature(self, per_m: f64) -> RodParams {
        RodParams {
            yield_curvature_per_m: per_m,
            ..self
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
    /// Rest Darboux vectors between neighbouring frames (the stress-free
    /// shape: the starting layout plus the plastic set), segments - 1.
    pub rest_darboux: Vec<Vector3<f64>>,
    /// The elastic-plastic law that moves [`Cable::rest_darboux`].
    pub plasticity: Plasticity,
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
        // The starting layout is the cable's set: it starts unstressed.
        let rest: Vec<Vector3<f64>> = (0..n_seg.saturating_sub(1))
            .map(|j| darboux(&q[j], &q[j + 1]))
            .collect();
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
            rest_darboux: rest.clone(),
            plasticity: Plasticity::new(&params, rest),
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

    #[inline]
    fn seg_w(&self, j: usize) -> f64 {
        if self.q_fixed[j] {
            0.0
        } else {
            self.seg_inv_inertia
        }
    }
}
