//! Contacts of the cable with itself (capsule against capsule) and with its own
//! plug (capsule against the plug's boxes), so that a cable cannot pass
//! through itself or through its plug.
//!
//! Detection runs once a step, like [`crate::physics::contacts`]: a contact keeps
//! where along each segment it acts (and, on the plug, the point and normal in
//! the shell frame S) and its normal; every substep re-measures the gap along
//! that normal from the current positions and projects it, with Coulomb
//! friction on the relative slip of the two points.
//!
//! Only segments that are awake cost anything: when nothing is awake the
//! detection returns at once; otherwise the bounding box of the awake segments
//! picks the candidate segments (sleeping ones only near awake ones), a sort
//! along x and a sweep over it give the pairs whose boxes overlap (sweep and
//! prune), and pairs of two sleeping segments, or of segments at most
//! [`NEIGHBOUR_SKIP`] apart along the chain, are skipped.

use nalgebra::{Point3, Vector3};
use parry3d_f64::query::{ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher};
use parry3d_f64::shape::{Capsule, Cuboid};

use cablebt_core::spec;

use crate::physics::cable::Cable;
use crate::physics::contacts::{MIN_INV_MASS_SHARE, plug_boxes};

/// Segments this close along the chain (or closer) never collide: their
/// centrelines could only meet where the cable folds tighter than its own
/// radius.
pub const NEIGHBOUR_SKIP: usize = 2;

/// The last segments before the plug that do not collide with it (they join
/// its overmould's rear face).
pub const PLUG_SKIP_SEGMENTS: usize = 3;

/// What the other side of a cable contact is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Partner {
    /// A point along segment `j` at parameter `t` in [0, 1].
    Segment {
        /// Segment index.
        j: usize,
        /// Where along it.
        t: f64,
    },
    /// A point on the plug's surface and the normal out of it, both in S.
    Plug {
        /// The touching point on the plug, in S.
        point_in_shell: Vector3<f64>,
        /// The normal out of the plug toward the cable, in S.
        normal_in_shell: Vector3<f64>,
    },
}

/// One contact of segment `i` with another part of the cable or the plug.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableContact {
    /// The segment.
    pub i: usize,
    /// Where along it, in [0, 1].
    pub s: f64,
    /// The other side.
    pub partner: Partner,
    /// The normal from the partner toward segment `i` (in B; for the plug the
    /// one in S counts).
    pub normal: Vector3<f64>,
    /// Normal positional impulse summed over the step, kg m.
    pub impulse_normal: f64,
    /// The part of `impulse_normal` a held plug's push has already counted.
    pub impulse_taken: f64,
}

/// Detects and solves the cable's contacts with itself and its plug.
#[derive(Debug, Default)]
pub struct CableContacts {
    contacts: Vec<CableContact>,
    candidates: Vec<Candidate>,
    manifold: ContactManifold<(), ()>,
    /// Static friction of the cable on itself and on the plug.
    pub mu_static: f64,
    /// Kinetic friction of the cable on itself and on the plug.
    pub mu_kinetic: f64,
    /// Whether these contacts are detected at all (on by default; off only to
    /// show what they prevent, or to measure what they cost).
    pub enabled: bool,
}

#[derive(Debug, Clone, Copy)]
struct Candidate {
    seg: usize,
    awake: bool,
    /// The margin plus the segment's motion over the step, m.
    grow: f64,
    min: Vector3<f64>,
    max: Vector3<f64>,
}

/// Closest points of segments `p0 p1` and `q0 q1`: the parameters along each.
fn closest_parameters(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> (f64, f64) {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    if a <= 1e-18 || e <= 1e-18 {
        return (0.0, 0.0);
    }
    let c = d1.dot(&r);
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    let mut s = if denom > 1e-18 * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

#[inline]
fn lerp(a: &Vector3<f64>, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
    a * (1.0 - t) + b * t
}

impl CableContacts {
    /// A detector with the cable's friction on itself
    /// ([`spec::sim_model::CABLE_SELF_FRICTION`], kinetic at the usual ratio).
    pub fn new() -> CableContacts {
        let mu = spec::sim_model::CABLE_SELF_FRICTION;
        CableContacts {
            mu_static: mu,
            mu_kinetic: mu * spec::sim_model::KINETIC_OVER_STATIC_FRICTION,
            enabled: true,
            ..CableContacts::default()
        }
    }

    /// The contacts of the current step.
    pub fn contacts(&self) -> &[CableContact] {
        &self.contacts
    }

    /// Finds the step's contacts between segments (at least one of them awake)
    /// and between awake segments and the plug (or any segment and an awake
    /// plug), within `margin_m` plus each part's motion over `dt`.
    pub fn detect(&mut self, cable: &Cable, seg_awake: &[bool], margin_m: f64, dt: f64) {
        self.contacts.clear();
        let n_seg = cable.segments().min(seg_awake.len());
        let plug_awake = cable.plug.as_ref().is_some_and(|p| p.awake);
        if !self.enabled || (!plug_awake && !seg_awake[..n_seg].iter().any(|a| *a)) {
            return;
        }
        let r = cable.params.radius_m;
        // One bound on the motion of every awake segment over the step
        // (sleeping nodes do not move).
        let mut fastest2: f64 = 0.0;
        for (j, awake) in seg_awake.iter().enumerate().take(n_seg) {
            if *awake {
                fastest2 = fastest2
                    .max(cable.v[j].norm_squared())
                    .max(cable.v[j + 1].norm_squared());
            }
        }
        let awake_grow = margin_m + fastest2.sqrt() * dt;
        let seg_box = |j: usize| {
            let (a, b) = (cable.x[j], cable.x[j + 1]);
            let grow = if seg_awake[j] { awake_grow } else { margin_m };
            let m = r + grow;
            (
                grow,
                a.inf(&b) - Vector3::repeat(m),
                a.sup(&b) + Vector3::repeat(m),
            )
        };
        // The awake segments' joint box, grown by a diameter: sleeping segments
        // outside it cannot touch an awake one.
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        self.candidates.clear();
        for (j, awake) in seg_awake.iter().enumerate().take(n_seg) {
            if *awake {
                let (grow, min, max) = seg_box(j);
                lo = lo.inf(&min);
                hi = hi.sup(&max);
                self.candidates.push(Candidate {
                    seg: j,
                    awake: true,
                    grow,
                    min,
                    max,
                });
            }
        }
        let grow = Vector3::repeat(2.0 * r);
        let (lo, hi) = (lo - grow, hi + grow);
        let awake_count = self.candidates.len();
        if awake_count > 0 {
            for (j, awake) in seg_awake.iter().enumerate().take(n_seg) {
                if *awake {
                    continue;
                }
                let (grow, min, max) = seg_box(j);
                let overlaps = (0..3).all(|a| min[a] <= hi[a] && max[a] >= lo[a]);
                if overlaps {
                    self.candidates.push(Candidate {
                        seg: j,
                        awake: false,
                        grow,
                        min,
                        max,
                    });
                }
            }
        }
        if awake_count > 0 {
            self.sweep_segments(cable, r, &(hi - lo));
        }
        if cable.plug.is_some() {
            self.detect_plug(
                cable,
                seg_awake,
                plug_awake,
                margin_m,
                awake_grow - margin_m,
                dt,
            );
        }
    }

    /// Sweep and prune along x over the candidates, then the closest points of
    /// each overlapping pair.
    fn sweep_segments(&mut self, cable: &Cable, r: f64, spread: &Vector3<f64>) {
        // Sweep along the wider of x and y (the cable lies on the board), the
        // other two axes tested per pair.
        let (u, v, w) = if spread.x >= spread.y {
            (0, 1, 2)
        } else {
            (1, 0, 2)
        };
        self.candidates
            .sort_unstable_by(|a, b| a.min[u].total_cmp(&b.min[u]));
        let cands = &self.candidates;
        for (k, a) in cands.iter().enumerate() {
            for b in &cands[k + 1..] {
                if b.min[u] > a.max[u] {
                    break;
                }
                if !(a.awake || b.awake)
                    || a.seg.abs_diff(b.seg) <= NEIGHBOUR_SKIP
                    || b.min[v] > a.max[v]
                    || b.max[v] < a.min[v]
                    || b.min[w] > a.max[w]
                    || b.max[w] < a.min[w]
                {
                    continue;
                }
                let (i, j) = (a.seg.min(b.seg), a.seg.max(b.seg));
                let (p0, p1) = (cable.x[i], cable.x[i + 1]);
                let (q0, q1) = (cable.x[j], cable.x[j + 1]);
                let (s, t) = closest_parameters(&p0, &p1, &q0, &q1);
                let d = lerp(&p0, &p1, s) - lerp(&q0, &q1, t);
                let dist = d.norm();
                // Within a diameter plus both segments' margin and motion.
                if dist > 2.0 * r + a.grow + b.grow {
                    continue;
                }
                let normal = if dist > 1e-9 {
                    d / dist
                } else {
                    let c = (p1 - p0).cross(&(q1 - q0));
                    if c.norm() > 1e-12 {
                        c.normalize()
                    } else {
                        Vector3::z()
                    }
                };
                self.contacts.push(CableContact {
                    i,
                    s,
                    partner: Partner::Segment { j, t },
                    normal,
                    impulse_normal: 0.0,
                    impulse_taken: 0.0,
                });
            }
        }
    }

    /// Segments against the plug's boxes (parry contact manifolds).
    fn detect_plug(
        &mut self,
        cable: &Cable,
        seg_awake: &[bool],
        plug_awake: bool,
        margin_m: f64,
        awake_motion: f64,
        dt: f64,
    ) {
        let Some(plug) = &cable.plug else { return };
        let r = cable.params.radius_m;
        let n_seg = cable.segments();
        let shell = plug.shell_in_board();
        let plug_m = (plug.vel.norm() + plug.omega.norm() * 0.04) * dt;
        for (centre, half) in plug_boxes() {
            let box_pose = shell * nalgebra::Translation3::from(centre);
            let cuboid = Cuboid::new(half);
            let reach = half.norm() + r + margin_m + plug_m;
            let box_centre = box_pose.translation.vector;
            for j in 0..n_seg.saturating_sub(PLUG_SKIP_SEGMENTS) {
                if !(plug_awake || seg_awake.get(j).copied().unwrap_or(false)) {
                    continue;
                }
                let (a, b) = (cable.x[j], cable.x[j + 1]);
                let seg_m = if seg_awake.get(j).copied().unwrap_or(false) {
                    awake_motion
                } else {
                    0.0
                };
                // Bounding spheres first.
                let mid = (a + b) * 0.5;
                let within = reach + 0.5 * cable.params.segment_length_m * 1.01 + seg_m;
                if (mid - box_centre).norm_squared() > within * within {
                    continue;
                }
                let capsule = Capsule::new(Point3::from(a), Point3::from(b), r);
                let prediction = margin_m + plug_m + seg_m;
                self.manifold.clear();
                self.manifold.points.clear();
                let pos12 = box_pose.inv_mul(&nalgebra::Isometry3::identity());
                let found = DefaultQueryDispatcher
                    .contact_manifold_convex_convex(
                        &pos12,
                        &cuboid,
                        &capsule,
                        None,
                        None,
                        prediction,
                        &mut self.manifold,
                    )
                    .is_ok();
                if !found {
                    continue;
                }
                let axis = b - a;
                let len2 = axis.norm_squared().max(1e-18);
                // Normal out of the box (toward the capsule), in the box frame
                // (whose axes are S's).
                let n_box = self.manifold.local_n1;
                for p in &self.manifold.points {
                    let on_capsule = p.local_p2.coords;
                    let s = ((on_capsule - a).dot(&axis) / len2).clamp(0.0, 1.0);
                    self.contacts.push(CableContact {
                        i: j,
                        s,
                        partner: Partner::Plug {
                            point_in_shell: centre + p.local_p1.coords,
                            normal_in_shell: n_box,
                        },
                        normal: shell.rotation * n_box,
                        impulse_normal: 0.0,
                        impulse_taken: 0.0,
                    });
                }
            }
        }
    }

    /// The push of the cable on a plug the fingers hold over the substep just
    /// solved (`h` seconds), N in B. A held plug is kinematic, so the
    /// projection moves only the cable: the normal impulse it gave the cable
    /// since the last call, over `h^2`, is the plug's push on the cable and so
    /// the cable's on the plug; and where the cable cannot move (held, asleep)
    /// the overlap left, times `stiffness_n_per_m` (the penalty the static
    /// world's push on a held plug is). Without it the fingers carried the plug
    /// through a cable trapped against the board or a fixture unfelt.
    pub fn held_plug_push(
        &mut self,
        cable: &Cable,
        h: f64,
        stiffness_n_per_m: f64,
    ) -> Vector3<f64> {
        let Some(plug) = &cable.plug else {
            return Vector3::zeros();
        };
        let r = cable.params.radius_m;
        let mut push = Vector3::zeros();
        for c in &mut self.contacts {
            let Partner::Plug {
                point_in_shell,
                normal_in_shell,
            } = c.partner
            else {
                continue;
            };
            let n = plug.rot * normal_in_shell;
            let fresh = c.impulse_normal - c.impulse_taken;
            c.impulse_taken = c.impulse_normal;
            if h > 0.0 {
                push -= n * (fresh / (h * h));
            }
            let on_plug = plug.point(&point_in_shell);
            let seg = lerp(&cable.x[c.i], &cable.x[c.i + 1], c.s);
            let gap = n.dot(&(seg - on_plug)) - r;
            if gap < 0.0 {
                push -= n * (stiffness_n_per_m * -gap);
            }
        }
        push
    }

    /// Projects every contact once, with friction (one call a substep, after
    /// the other contacts).
    pub fn solve(&mut self, cable: &mut Cable) {
        if self.contacts.is_empty() {
            return;
        }
        let r = cable.params.radius_m;
        let min_w = MIN_INV_MASS_SHARE * cable.node_inv_mass;
        let (mu_s, mu_k) = (self.mu_static, self.mu_kinetic);
        for c in &mut self.contacts {
            let (i, s) = (c.i, c.s);
            let seg_point = |cable: &Cable| lerp(&cable.x[i], &cable.x[i + 1], s);
            let seg_prev = |cable: &Cable| lerp(&cable.x_prev[i], &cable.x_prev[i + 1], s);
            let seg_w = |cable: &Cable, n: &Vector3<f64>| {
                (1.0 - s) * (1.0 - s) * cable.inv_mass_along(i, n)
                    + s * s * cable.inv_mass_along(i + 1, n)
            };
            match c.partner {
                Partner::Segment { j, t } => {
                    let n = c.normal;
                    let other = |cable: &Cable| lerp(&cable.x[j], &cable.x[j + 1], t);
                    let gap = n.dot(&(seg_point(cable) - other(cable))) - 2.0 * r;
                    if gap >= 0.0 {
                        continue;
                    }
                    let other_w = |cable: &Cable, n: &Vector3<f64>| {
                        (1.0 - t) * (1.0 - t) * cable.inv_mass_along(j, n)
                            + t * t * cable.inv_mass_along(j + 1, n)
                    };
                    let w = seg_w(cable, &n) + other_w(cable, &n);
                    if w <= min_w {
                        continue;
                    }
                    let dl = -gap / w;
                    let push = |cable: &mut Cable, p: &Vector3<f64>| {
                        cable.apply(i, &(p * (1.0 - s)));
                        cable.apply(i + 1, &(p * s));
                        cable.apply(j, &(p * -(1.0 - t)));
                        cable.apply(j + 1, &(p * -t));
                    };
                    push(cable, &(n * dl));
                    c.impulse_normal += dl;
                    let other_prev = lerp(&cable.x_prev[j], &cable.x_prev[j + 1], t);
                    let rel = (seg_point(cable) - seg_prev(cable)) - (other(cable) - other_prev);
                    let slip = rel - n * rel.dot(&n);
                    let sl = slip.norm();
                    if sl < 1e-15 {
                        continue;
                    }
                    let dir = slip / sl;
                    let wt = seg_w(cable, &dir) + other_w(cable, &dir);
                    if wt <= 0.0 {
                        continue;
                    }
                    let stick = sl / wt;
                    let f = if stick <= mu_s * dl { stick } else { mu_k * dl };
                    push(cable, &(dir * -f));
                }
                Partner::Plug {
                    point_in_shell,
                    normal_in_shell,
                } => {
                    let Some(plug) = &cable.plug else { continue };
                    let n = plug.rot * normal_in_shell;
                    let on_plug = plug.point(&point_in_shell);
                    let on_plug_prev =
                        plug.com_prev + plug.rot_prev * (point_in_shell - plug.com_in_shell);
                    let gap = n.dot(&(seg_point(cable) - on_plug)) - r;
                    if gap >= 0.0 {
                        continue;
                    }
                    let w = seg_w(cable, &n) + plug.inv_mass_at(&on_plug, &n);
                    if w <= min_w {
                        continue;
                    }
                    let dl = -gap / w;
                    let last = cable.nodes() - 1;
                    let push = |cable: &mut Cable, p: &Vector3<f64>, at: &Vector3<f64>| {
                        cable.apply(i, &(p * (1.0 - s)));
                        cable.apply(i + 1, &(p * s));
                        if let Some(plug) = &mut cable.plug {
                            plug.apply_at(at, &(-p));
                            cable.x[last] = plug.attach();
                        }
                    };
                    push(cable, &(n * dl), &on_plug);
                    c.impulse_normal += dl;
                    let Some(plug) = &cable.plug else { continue };
                    let on_plug_now = plug.point(&point_in_shell);
                    let rel = (seg_point(cable) - seg_prev(cable)) - (on_plug_now - on_plug_prev);
                    let slip = rel - n * rel.dot(&n);
                    let sl = slip.norm();
                    if sl < 1e-15 {
                        continue;
                    }
                    let dir = slip / sl;
                    let wt = seg_w(cable, &dir) + plug.inv_mass_at(&on_plug_now, &dir);
                    if wt <= 0.0 {
                        continue;
                    }
                    let stick = sl / wt;
                    let f = if stick <= mu_s * dl { stick } else { mu_k * dl };
                    push(cable, &(dir * -f), &on_plug_now);
                }
            }
        }
    }
}
