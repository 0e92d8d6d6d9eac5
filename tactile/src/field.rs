//! The marker displacement field, fitted to the three patterns of the paper
//! (spreading, uniform shift, spiral) around the contact.

use nalgebra::{Matrix4, Vector2, Vector4};
use serde::{Deserialize, Serialize};

use crate::contact::ContactEllipse;

/// Shapes of the displacement patterns (kernel lengths), part of a sensor's
/// calibration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldParams {
    /// Distance from a normal load at which the markers' radial displacement
    /// peaks, m.
    pub spread_length_m: f64,
    /// Decay length of the shift under a traction, m.
    pub shift_length_m: f64,
}

impl Default for FieldParams {
    fn default() -> Self {
        Self {
            spread_length_m: 0.003,
            shift_length_m: 0.003,
        }
    }
}

/// The displacement field of one frame, as the amplitudes of the three
/// patterns (before calibration to forces).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FieldFit {
    /// Spreading amplitude: peak radial displacement, m (grows with normal force).
    pub spread_m: f64,
    /// Uniform shift under the load, m, in P (follows the shear).
    pub shift_m: Vector2<f64>,
    /// Spiral amplitude, m: the shift a unit torque's tractions make, times
    /// the torque (follows it, positive counter-clockwise on screen).
    pub twist_m: f64,
    /// Half the length of cable the load was found on, m (0: the contact
    /// ellipse itself).
    pub load_half_length_m: f64,
    /// Root-mean-square residual of the fit, m.
    pub residual_rms_m: f64,
    /// Markers the fit used.
    pub markers: usize,
}

/// Sample points over the contact ellipse, as fractions of its semi-axes.
const SAMPLES_ALONG: [f64; 5] = [-0.8, -0.4, 0.0, 0.4, 0.8];
const SAMPLES_ACROSS: [f64; 3] = [-0.5, 0.0, 0.5];
/// Half-lengths of cable a load may be carried on, m.
const LINE_HALF_LENGTHS_M: [f64; 12] = [
    0.0005, 0.001, 0.0015, 0.002, 0.003, 0.004, 0.005, 0.006, 0.007, 0.008, 0.009, 0.010,
];
/// Samples along a line load.
const LINE_SAMPLES: usize = 9;

/// Smallest sum of squared sample radii normalising the spiral, m^2.
const MIN_TWIST_R2_M2: f64 = 1e-8;

/// Half the pad's extent, m (x, y).
fn pad_half_extent_m() -> Vector2<f64> {
    use cablebt_core::spec::tactile as spec;
    Vector2::new(
        f64::from(spec::WIDTH_PX) * spec::M_PER_PX / 2.0,
        f64::from(spec::HEIGHT_PX) * spec::M_PER_PX / 2.0,
    )
}

/// How far from `center` along `direction` the pad's edge lies, m.
fn distance_to_edge_m(center: &Vector2<f64>, direction: &Vector2<f64>) -> f64 {
    let half = pad_half_extent_m();
    let mut t = f64::INFINITY;
    for (c, d, h) in [
        (center.x, direction.x, half.x),
        (center.y, direction.y, half.y),
    ] {
        if d.abs() > 1e-12 {
            let edge = if d > 0.0 { h } else { -h };
            t = t.min((edge - c) / d);
        }
    }
    t.max(0.0)
}

/// Fits the displacement field `displacement_m` of markers at rest at `rest_m`
/// (both in P, m) to the patterns a load on `contact` makes: a spreading, a
/// shift and a spiral about the contact centre. Each pattern is the mean over
/// sample points of the load of a point-load kernel (the load is distributed).
/// Where the load lies is chosen by the smallest residual among the contact
/// ellipse and straight pieces of cable centred on it along its major axis
/// (0.5 to 10 mm a side, cut where the nearer end meets the pad's edge): a
/// cable held across the pad drags the gel over more than its imprint, a short
/// one over less. The spiral is normalised so its amplitude
/// is the torque times the shift gain, whatever the length. `None` with fewer
/// than six markers.
pub fn fit_field(
    rest_m: &[Vector2<f64>],
    displacement_m: &[Vector2<f64>],
    contact: &ContactEllipse,
    params: &FieldParams,
) -> Option<FieldFit> {
    if rest_m.len() < 6 || rest_m.len() != displacement_m.len() {
        return None;
    }
    let (sin, cos) = contact.angle_rad.sin_cos();
    let along = Vector2::new(cos, sin);
    let across = Vector2::new(-sin, cos);
    let mut samples = Vec::with_capacity(SAMPLES_ALONG.len() * SAMPLES_ACROSS.len());
    for s in SAMPLES_ALONG {
        for t in SAMPLES_ACROSS {
            samples.push(
                contact.center_m
                    + along * (s * contact.semi_major_m)
                    + across * (t * contact.semi_minor_m),
            );
        }
    }
    let mut best = fit_on(rest_m, displacement_m, &contact.center_m, &samples, params)?;
    let mut best_samples = samples.clone();
    // Centred on the contact (the load's centroid), cut where the nearer end
    // meets the pad's edge.
    let reach = distance_to_edge_m(&contact.center_m, &along)
        .min(distance_to_edge_m(&contact.center_m, &-along));
    let mut last_half = 0.0;
    for half_length in LINE_HALF_LENGTHS_M {
        let half = half_length.min(reach);
        if half <= last_half {
            continue;
        }
        last_half = half;
        samples.clear();
        for i in 0..LINE_SAMPLES {
            let f = i as f64 / (LINE_SAMPLES - 1) as f64;
            samples.push(contact.center_m + along * (half * (2.0 * f - 1.0)));
        }
        if let Some(mut fit) = fit_on(rest_m, displacement_m, &contact.center_m, &samples, params)
            && fit.residual_rms_m < best.residual_rms_m
        {
            fit.load_half_length_m = half;
            best = fit;
            best_samples.clone_from(&samples);
        }
    }
    // On the chosen load, markers that fit badly (a dot half under the
    // imprint's edge, a wrong match, a jitter far out in the tail) are
    // down-weighted (Huber, robust scale from the median residual).
    let columns = columns_on(rest_m, &contact.center_m, &best_samples, params);
    let mut weights = vec![1.0; rest_m.len()];
    let mut x = solve(&columns, displacement_m, &weights)?;
    let mut residuals = vec![0.0; rest_m.len()];
    for _ in 0..ROBUST_PASSES {
        for ((r, c), u) in residuals.iter_mut().zip(&columns).zip(displacement_m) {
            *r = residual(c, &x, u);
        }
        let mut sorted = residuals.clone();
        let mid = sorted.len() / 2;
        let (_, median, _) = sorted.select_nth_unstable_by(mid, f64::total_cmp);
        // A 2-D residual's median is 1.18 sigma of each component.
        let limit = HUBER_SIGMAS * (*median / 1.177).max(MIN_RESIDUAL_M);
        for (w, r) in weights.iter_mut().zip(&residuals) {
            *w = if *r > limit { limit / r } else { 1.0 };
        }
        x = solve(&columns, displacement_m, &weights)?;
    }
    best.spread_m = x[0];
    best.shift_m = Vector2::new(x[1], x[2]);
    best.twist_m = x[3];
    Some(best)
}

/// Robust reweighting passes of the final fit.
const ROBUST_PASSES: usize = 2;
/// Residuals beyond this many sigmas (per component) are down-weighted.
const HUBER_SIGMAS: f64 = 2.0;
/// Smallest residual scale, m (a hundredth of a pixel): a noiseless field.
const MIN_RESIDUAL_M: f64 = 6.25e-7;

/// The four patterns' displacements at each marker, for a load at `samples`:
/// spreading, shift along x, shift along y, spiral.
fn columns_on(
    rest_m: &[Vector2<f64>],
    center_m: &Vector2<f64>,
    samples: &[Vector2<f64>],
    params: &FieldParams,
) -> Vec<[Vector2<f64>; 4]> {
    let cn = params.spread_length_m;
    let cs = params.shift_length_m;
    let n = samples.len() as f64;
    let sum_r2 = samples
        .iter()
        .map(|p| (p - center_m).norm_squared())
        .sum::<f64>()
        .max(MIN_TWIST_R2_M2);
    rest_m
        .iter()
        .map(|m| {
            let (mut spread, mut shift, mut twist) = (Vector2::zeros(), 0.0, Vector2::zeros());
            for p in samples {
                let d = m - p;
                let d2 = d.norm_squared();
                spread += d * (2.0 * cn / (d2 + cn * cn));
                let g = cs / (d2 + cs * cs).sqrt();
                shift += g;
                let r = p - center_m;
                twist += Vector2::new(r.y, -r.x) * g;
            }
            [
                spread / n,
                Vector2::new(shift / n, 0.0),
                Vector2::new(0.0, shift / n),
                twist / sum_r2,
            ]
        })
        .collect()
}

/// Weighted least-squares amplitudes of the patterns.
fn solve(
    columns: &[[Vector2<f64>; 4]],
    displacement_m: &[Vector2<f64>],
    weights: &[f64],
) -> Option<Vector4<f64>> {
    let mut ata = Matrix4::<f64>::zeros();
    let mut atb = Vector4::<f64>::zeros();
    for ((c, u), w) in columns.iter().zip(displacement_m).zip(weights) {
        for a in 0..4 {
            atb[a] += w * c[a].dot(u);
            for b in 0..4 {
                ata[(a, b)] += w * c[a].dot(&c[b]);
            }
        }
    }
    Some(ata.cholesky()?.solve(&atb))
}

/// How far a marker's displacement lies from the fitted patterns', m.
fn residual(c: &[Vector2<f64>; 4], x: &Vector4<f64>, u: &Vector2<f64>) -> f64 {
    (u - (c[0] * x[0] + c[1] * x[1] + c[2] * x[2] + c[3] * x[3])).norm()
}

/// The least-squares amplitudes of the three patterns of a load at `samples`.
fn fit_on(
    rest_m: &[Vector2<f64>],
    displacement_m: &[Vector2<f64>],
    center_m: &Vector2<f64>,
    samples: &[Vector2<f64>],
    params: &FieldParams,
) -> Option<FieldFit> {
    let cn = params.spread_length_m;
    let cs = params.shift_length_m;
    let n = samples.len() as f64;
    // A unit torque as tractions turning about the centre, growing with the
    // radius: traction_k = perp(r_k) / sum r^2 (its moment is 1).
    let sum_r2 = samples
        .iter()
        .map(|p| (p - center_m).norm_squared())
        .sum::<f64>()
        .max(MIN_TWIST_R2_M2);
    let mut ata = Matrix4::<f64>::zeros();
    let mut atb = Vector4::<f64>::zeros();
    let mut btb = 0.0;
    for (m, u) in rest_m.iter().zip(displacement_m) {
        let (mut spread, mut shift, mut twist) = (Vector2::zeros(), 0.0, Vector2::zeros());
        for p in samples {
            let d = m - p;
            let d2 = d.norm_squared();
            spread += d * (2.0 * cn / (d2 + cn * cn));
            let g = cs / (d2 + cs * cs).sqrt();
            shift += g;
            let r = p - center_m;
            // Counter-clockwise on screen (y down): (r_y, -r_x).
            twist += Vector2::new(r.y, -r.x) * g;
        }
        let columns = [
            spread / n,
            Vector2::new(shift / n, 0.0),
            Vector2::new(0.0, shift / n),
            twist / sum_r2,
        ];
        for a in 0..4 {
            atb[a] += columns[a].dot(u);
            for b in 0..4 {
                ata[(a, b)] += columns[a].dot(&columns[b]);
            }
        }
        btb += u.norm_squared();
    }
    let decomposition = ata.cholesky()?;
    let x = decomposition.solve(&atb);
    // |Ax - b|^2 = b'b - 2 x'A'b + x'A'A x.
    let residual2 = (btb - 2.0 * x.dot(&atb) + x.dot(&(ata * x))).max(0.0);
    Some(FieldFit {
        spread_m: x[0],
        shift_m: Vector2::new(x[1], x[2]),
        twist_m: x[3],
        load_half_length_m: 0.0,
        residual_rms_m: (residual2 / rest_m.len() as f64).sqrt(),
        markers: rest_m.len(),
    })
}
