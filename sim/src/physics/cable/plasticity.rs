//! The cable's elastic-plastic set: a return mapping on the rest Darboux
//! vectors with linear kinematic hardening.
//!
//! Per pair of neighbouring frames, with the Darboux vector `k` (rotation from
//! one frame to the next, about d1, d2, d3), the rest vector `k_p` and the
//! starting layout's `k_0` (stress free, no back stress):
//! - elastic moment `K (k - k_p)` per axis (`K` = EI, EI, GJ), back moment
//!   `H (k_p - k_0)` with `H = r K` (linear kinematic hardening,
//!   `r` = [`spec::sim_model::CABLE_HARDENING_OVER_STIFFNESS`]);
//! - yield when the relative moment, scaled per axis by its yield
//!   `K y` (`y` = the yield curvature times `l` about d1 and d2, and
//!   [`spec::sim_model::CABLE_TWIST_YIELD_OVER_BEND`] times that about d3),
//!   leaves the unit ball: `|eta| > 1` with
//!   `eta = (k - k_p - r (k_p - k_0)) / y`;
//! - return mapping (closest point in that scaled space): `k_p` moves along
//!   `eta` by `y (|eta| - 1) / (|eta| (1 + r))`, which puts `eta` back on the
//!   unit sphere.
//!
//! Held at a curvature `k > y`, a bend keeps the set `(k - y) / (1 + r)` when let
//! go (a fraction `(1 - y / k) / (1 + r)` of the bend); the Bauschinger effect
//! of kinematic hardening makes a reverse bend yield earlier. Once a step.

use nalgebra::Vector3;

use cablebt_core::spec;

use super::rotation::darboux;
use super::{Cable, RodParams};

/// The parameters and memory of the elastic-plastic law.
#[derive(Debug, Clone)]
pub struct Plasticity {
    /// Darboux vectors of the starting layout (the set without back stress),
    /// segments - 1.
    pub layout_darboux: Vec<Vector3<f64>>,
    /// Yield rotation between neighbouring frames about d1, d2, d3, rad.
    pub yield_rotation_rad: Vector3<f64>,
    /// Kinematic hardening modulus over the elastic stiffness.
    pub hardening_ratio: f64,
}

impl Plasticity {
    /// The law for a rod of `params` whose starting layout has the Darboux
    /// vectors `layout`.
    pub fn new(params: &RodParams, layout: Vec<Vector3<f64>>) -> Plasticity {
        let bend = params.yield_curvature_per_m * params.segment_length_m;
        Plasticity {
            layout_darboux: layout,
            yield_rotation_rad: Vector3::new(
                bend,
                bend,
                bend * spec::sim_model::CABLE_TWIST_YIELD_OVER_BEND,
            ),
            hardening_ratio: spec::sim_model::CABLE_HARDENING_OVER_STIFFNESS,
        }
    }

    /// The rest vector after the return mapping of the Darboux vector `k`
    /// against the rest vector `rest` of pair `j`; `None` inside the yield
    /// surface.
    #[inline]
    pub fn returned(
        &self,
        j: usize,
        k: &Vector3<f64>,
        rest: &Vector3<f64>,
    ) -> Option<Vector3<f64>> {
        let r = self.hardening_ratio;
        let y = &self.yield_rotation_rad;
        let relative = k - rest - (rest - self.layout_darboux[j]) * r;
        let eta = relative.component_div(y);
        let n2 = eta.norm_squared();
        if n2 <= 1.0 {
            return None;
        }
        let n = n2.sqrt();
        Some(rest + y.component_mul(&eta) * ((n - 1.0) / (n * (1.0 + r))))
    }
}

impl Cable {
    /// Plastic flow of the cable's set over the busy pairs (return mapping, see
    /// the module's doc). Called once a step.
    pub fn plastic_flow(&mut self) {
        let last_pair = self.q.len().saturating_sub(1);
        for r in &self.ranges {
            for j in r.start.saturating_sub(1)..r.end.min(last_pair) {
                let k = darboux(&self.q[j], &self.q[j + 1]);
                if let Some(rest) = self.plasticity.returned(j, &k, &self.rest_darboux[j]) {
                    self.rest_darboux[j] = rest;
                }
            }
        }
    }

    /// The plastic part of the set of pair `j` (rest minus starting layout), rad.
    pub fn plastic_darboux(&self, j: usize) -> Vector3<f64> {
        self.rest_darboux[j] - self.plasticity.layout_darboux[j]
    }
}
