//! Sleeping: nodes and islands at rest fall asleep; force, speed and
//! nearby movers wake them (see the module docs of [`super`]).

use super::*;

impl World {
    /// Wakes a sleeping run's end node when the awake cable next to it moves
    /// faster than [`WAKE_SPEED_M_PER_S`], or when the force the awake cable
    /// exerts on it has changed, since it settled, by more than the static
    /// friction of the whole run (at most [`WAKE_FRICTION_NODES`] nodes) plus
    /// [`WAKE_FORCE_TOLERANCE_N`], or its upward part by more than the node's
    /// weight (it is being peeled off), or when the force exceeds
    /// [`WAKE_ABSOLUTE_FORCE_N`] at all.
    ///
    /// The change, not the force itself: a run falls asleep in equilibrium, and
    /// the elastic stress a resting cable keeps (a bend held by friction further
    /// along, a span between supports, a plug's weight) is balanced by the
    /// sleeping side, which exerts no force the awake side could measure.
    pub(super) fn wake_by_force(&mut self, gravity: &Vector3<f64>) {
        let g = gravity.norm();
        let up = if g > 0.0 { -gravity / g } else { Vector3::z() };
        let weight = g / self.cable.node_inv_mass;
        let mu = self.friction.board.min(self.friction.fixture);
        let n = self.cable.nodes();
        let mut is_end = vec![false; n];
        let mut k = 0;
        while k < n {
            if !self.sleep.asleep[k] {
                k += 1;
                continue;
            }
            let a = k;
            while k < n && self.sleep.asleep[k] {
                k += 1;
            }
            let b = k - 1;
            let held = (b - a + 1).min(WAKE_FRICTION_NODES) as f64;
            for (e, outside) in [(a, a.checked_sub(1)), (b, Some(b + 1).filter(|o| *o < n))] {
                let Some(o) = outside else { continue };
                is_end[e] = true;
                let f = self.sleep.force[e];
                let moving = self.cable.v[o].norm() > WAKE_SPEED_M_PER_S;
                let (steps, reference) = &mut self.sleep.reference_force[e];
                *steps = steps.saturating_add(1);
                let change = match reference {
                    Some(reference) => f - *reference,
                    None => {
                        if *steps >= WAKE_REFERENCE_STEPS {
                            *reference = Some(f);
                        }
                        Vector3::zeros()
                    }
                };
                let lifted = change.dot(&up) > weight;
                // Whatever the reference, a pull this hard is no resting stress
                // (also while the reference is still being waited for).
                let pushed = change.norm() > mu * weight * held + WAKE_FORCE_TOLERANCE_N
                    || f.norm() > WAKE_ABSOLUTE_FORCE_N;
                if moving || lifted || pushed {
                    if self.sleep.asleep[e] {
                        self.sleep.wakes[if lifted {
                            0
                        } else if pushed {
                            1
                        } else {
                            2
                        }] += 1;
                    }
                    self.wake(e);
                }
            }
        }
        for (reference, end) in self.sleep.reference_force.iter_mut().zip(&is_end) {
            if !end {
                *reference = (0, None);
            }
        }
        let mut forces = std::mem::take(&mut self.sleep.force);
        if let Some(p) = &mut self.cable.plug
            && !p.awake
        {
            let r = forces[n - 1];
            let plug_weight = spec::plug::MASS_KG * g;
            let lift = r.dot(&up);
            let horizontal = (r - up * lift).norm();
            let moving = n >= 2 && self.cable.v[n - 2].norm() > WAKE_SPEED_M_PER_S;
            if moving
                || lift > 2.0 * plug_weight
                || horizontal > mu * plug_weight + WAKE_FORCE_TOLERANCE_N
            {
                p.awake = true;
                self.mobility_dirty = true;
                self.sleep.plug_calm = 0;
            }
        }
        for f in forces.iter_mut() {
            *f = Vector3::zeros();
        }
        self.sleep.force = forces;
    }

    pub(super) fn wake_near_movers(
        &mut self,
        tcp0: &Isometry3<f64>,
        tcp1: &Isometry3<f64>,
        width: f64,
    ) {
        let cuboid = Cuboid::new(finger_half_extents());
        let mut zones: Vec<Aabb> = Vec::new();
        for tcp in [tcp0, tcp1] {
            let f = finger_poses(tcp, width);
            for pose in &f.pose {
                zones.push(cuboid.compute_aabb(pose).loosened(WAKE_DISTANCE_M));
            }
        }
        if let Some(p) = &self.cable.plug
            && p.awake
        {
            let shell = p.shell_in_board();
            for (centre, half) in crate::physics::contacts::plug_boxes() {
                let pose = shell * Translation3::from(centre);
                zones.push(
                    Cuboid::new(half)
                        .compute_aabb(&pose)
                        .loosened(WAKE_DISTANCE_M),
                );
            }
        }
        let finger_zones = 4;
        let all_zones = zones.iter().skip(1).fold(zones[0], |all, z| all.merged(z));
        let mut plug_near = false;
        for k in 0..self.cable.nodes() {
            let x = Point3::from(self.cable.x[k]);
            if !all_zones.contains_local_point(&x) {
                continue;
            }
            let is_plug = self.cable.is_plug_node(k);
            // The plug's own zone does not wake the plug.
            let zones_here = if is_plug {
                &zones[..finger_zones]
            } else {
                &zones[..]
            };
            if zones_here.iter().any(|z| z.contains_local_point(&x)) {
                if self.sleep.asleep[k] {
                    self.sleep.wakes[2] += 1;
                    self.wake(k);
                }
                self.sleep.calm[k] = 0;
                if is_plug {
                    plug_near = true;
                }
            }
        }
        if plug_near {
            if let Some(p) = &mut self.cable.plug {
                p.awake = true;
                self.mobility_dirty = true;
            }
            self.sleep.plug_calm = 0;
        }
    }

    pub(super) fn mark_support(&mut self, contacts: &[Contact]) {
        self.sleep.supported.fill(false);
        self.sleep.plug_supported = false;
        for c in contacts {
            if c.impulse_normal <= 0.0 || !matches!(c.other, Other::Static(_)) {
                continue;
            }
            match c.body {
                Body::Node(k) => self.sleep.supported[k] = true,
                Body::Segment { j, t } => {
                    if t < 0.75 {
                        self.sleep.supported[j] = true;
                    }
                    if t > 0.25 {
                        self.sleep.supported[j + 1] = true;
                    }
                }
                Body::Plug(_) => self.sleep.plug_supported = true,
            }
        }
    }

    /// Whether node `k` is held by something other than the cable (the clamp,
    /// the grip, a holder): it never sleeps and bounds the islands.
    pub(super) fn anchored(&self, k: usize) -> bool {
        (k == 0 && self.cable.clamp_frame.is_some())
            || self.grip.member[k]
            || self.holders.iter().any(|h| h.node == k)
    }

    /// Counts each node's calm steps (slower than [`SLEEP_SPEED_M_PER_S`]) and
    /// puts to sleep, after [`SLEEP_AFTER_STEPS`] calm steps:
    /// - a node that rests on a static shape, on its own (friction holds it);
    /// - a whole island, every node between two anchors or sleeping runs (and
    ///   the plug if the island reaches it), when all of it is calm: it is in
    ///   equilibrium however it is carried (a span between two supports, a
    ///   stretch held up by its own stiffness, a hanging plug), as rigid-body
    ///   engines put islands to sleep.
    pub(super) fn fall_asleep(&mut self) {
        let n = self.cable.nodes();
        for k in 0..n {
            if self.sleep.asleep[k] || self.cable.is_plug_node(k) || self.anchored(k) {
                continue;
            }
            if self.cable.v[k].norm() < SLEEP_SPEED_M_PER_S {
                self.sleep.calm[k] = self.sleep.calm[k].saturating_add(1);
            } else {
                self.sleep.calm[k] = 0;
            }
            if self.sleep.calm[k] >= SLEEP_AFTER_STEPS && self.sleep.supported[k] {
                self.sleep.asleep[k] = true;
                self.mobility_dirty = true;
                self.cable.v[k] = Vector3::zeros();
            }
        }
        let mut plug_calm = false;
        if let Some(p) = &mut self.cable.plug
            && p.awake
        {
            let calm = p.vel.norm() < SLEEP_SPEED_M_PER_S && p.omega.norm() < 0.01;
            self.sleep.plug_calm = if calm { self.sleep.plug_calm + 1 } else { 0 };
            plug_calm = self.sleep.plug_calm >= SLEEP_AFTER_STEPS;
            if plug_calm && self.sleep.plug_supported {
                p.awake = false;
                self.mobility_dirty = true;
                p.vel = Vector3::zeros();
                p.omega = Vector3::zeros();
            }
        }
        // Islands.
        let plug_still = self.cable.plug.as_ref().is_none_or(|p| !p.awake);
        let mut k = 0;
        while k < n {
            if self.sleep.asleep[k] || self.anchored(k) {
                k += 1;
                continue;
            }
            let a = k;
            while k < n && !self.sleep.asleep[k] && !self.anchored(k) {
                k += 1;
            }
            let calm = (a..k).all(|i| {
                if self.cable.is_plug_node(i) {
                    plug_still || plug_calm
                } else {
                    self.sleep.calm[i] >= SLEEP_AFTER_STEPS
                }
            });
            if !calm {
                continue;
            }
            for i in a..k {
                if self.cable.is_plug_node(i) {
                    if let Some(p) = &mut self.cable.plug {
                        p.awake = false;
                        self.mobility_dirty = true;
                        p.vel = Vector3::zeros();
                        p.omega = Vector3::zeros();
                    }
                } else {
                    self.sleep.asleep[i] = true;
                    self.mobility_dirty = true;
                    self.cable.v[i] = Vector3::zeros();
                }
            }
        }
    }
}
