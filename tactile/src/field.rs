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
    /// Uniform shift right at the contact, m, in P (follows the shear).
    pub shift_m: Vector2<f64>,
    /// Spiral amplitude: shift at the contact's rms radius, m, positive
    /// counter-clockwise on screen (follows the torque).
    pub twist_m: f64,
    /// Root-mean-square residual of the fit, m.
    pub residual_rms_m: f64,
    /// Markers the fit used.
    pub markers: usize,
}

/// Sample points over the contact ellipse, as fractions of its semi-axes.
const SAMPLES_ALONG: [f64; 5] = [-0.8, -0.4, 0.0, 0.4, 0.8];
const SAMPLES_ACROSS: [f64; 3] = [-0.5, 0.0, 0.5];

/// Smallest radius used to normalise the spiral pattern, m.
const MIN_TWIST_RADIUS_M: f64 = 0.0005;

/// Fits the displacement field `displacement_m` of markers at rest at `rest_m`
/// (both in P, m) to the patterns a load on `contact` makes: a spreading and a
/// spiral about the contact, and a shift. Each pattern is the mean over points
/// spread over the contact ellipse of a point-load kernel (the contact is a
/// distributed load, not a point). `None` with fewer than six markers.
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
    let mut samples = [Vector2::zeros(); SAMPLES_ALONG.len() * SAMPLES_ACROSS.len()];
    let mut k = 0;
    for s in SAMPLES_ALONG {
        for t in SAMPLES_ACROSS {
            samples[k] = contact.center_m
                + along * (s * contact.semi_major_m)
                + across * (t * contact.semi_minor_m);
            k += 1;
        }
    }
    let twist_radius = (samples
        .iter()
        .map(|p| (p - contact.center_m).norm_squared())
        .sum::<f64>()
        / samples.len() as f64)
        .sqrt()
        .max(MIN_TWIST_RADIUS_M);
    let cn = params.spread_length_m;
    let cs = params.shift_length_m;
    let n = samples.len() as f64;
    let mut ata = Matrix4::<f64>::zeros();
    let mut atb = Vector4::<f64>::zeros();
    let mut btb = 0.0;
    for (m, u) in rest_m.iter().zip(displacement_m) {
        let (mut spread, mut shift, mut twist) = (Vector2::zeros(), 0.0, Vector2::zeros());
        for p in &samples {
            let d = m - p;
            let d2 = d.norm_squared();
            spread += d * (2.0 * cn / (d2 + cn * cn));
            let g = cs / (d2 + cs * cs).sqrt();
            shift += g;
            let r = p - contact.center_m;
            // Counter-clockwise on screen (y down): (r_y, -r_x).
            twist += Vector2::new(r.y, -r.x) * (g / twist_radius);
        }
        let columns = [
            spread / n,
            Vector2::new(shift / n, 0.0),
            Vector2::new(0.0, shift / n),
            twist / n,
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
        residual_rms_m: (residual2 / rest_m.len() as f64).sqrt(),
        markers: rest_m.len(),
    })
}
