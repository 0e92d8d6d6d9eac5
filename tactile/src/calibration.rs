//! Per-sensor calibration: the reference frame, the segmentation and field
//! parameters, and the scale factors from image features to forces, fitted by
//! least squares against known loads.

use std::path::{Path, PathBuf};

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

use crate::TactileError;
use crate::contact::{ContactEllipse, SegmentationParams};
use crate::field::{FieldFit, FieldParams, fit_field};
use crate::image::{HEIGHT, RgbImage, WIDTH};
use crate::markers::MarkerParams;
use crate::pipeline::TactilePipeline;

/// Full scale of the normal force the sensor is calibrated over, N (the
/// gripper's largest grip force).
pub const NORMAL_FORCE_FULL_SCALE_N: f64 = cablebt_core::spec::gripper::MAX_FORCE_N;
/// Full scale of the shear, N (a cable dragged at the gripper's mid forces
/// with the finger friction of the spec stays below it).
pub const SHEAR_FULL_SCALE_N: f64 = 10.0;
/// Full scale of the in-plane torque, N m (10 N of opposed traction 5 mm
/// either side of the contact centre).
pub const TORQUE_FULL_SCALE_NM: f64 = 0.05;

/// From image features to forces.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceScales {
    /// Normal force at zero area and spreading, N.
    pub normal_offset_n: f64,
    /// Normal force per pressed area (the imprint less its round ends), N/m^2.
    pub normal_n_per_area_m2: f64,
    /// Normal force per metre of spreading amplitude, N/m.
    pub normal_n_per_spread_m: f64,
    /// Half-width at which the imprint stops widening with force (the gel
    /// round a deeply pressed short piece of cable), m: imprints at least this
    /// wide read the normal force from the spreading alone. Fitted as just
    /// under the widest calibration imprint when several share that width;
    /// 1 m (never) otherwise.
    pub saturated_half_width_m: f64,
    /// Normal force at zero spreading for a saturated imprint, N.
    pub saturated_offset_n: f64,
    /// Normal force per metre of spreading for a saturated imprint, N/m.
    pub saturated_n_per_spread_m: f64,
    /// Shear per metre of uniform marker shift, N/m.
    pub shear_n_per_shift_m: f64,
    /// Torque per metre of spiral amplitude, N m/m.
    pub torque_nm_per_twist_m: f64,
}

impl ForceScales {
    /// Scales that pass the features through unchanged (before a fit).
    pub fn identity() -> ForceScales {
        ForceScales {
            normal_offset_n: 0.0,
            normal_n_per_area_m2: 1.0,
            normal_n_per_spread_m: 0.0,
            saturated_half_width_m: NEVER_SATURATED_M,
            saturated_offset_n: 0.0,
            saturated_n_per_spread_m: 0.0,
            shear_n_per_shift_m: 1.0,
            torque_nm_per_twist_m: 1.0,
        }
    }

    /// Normal force (N, at least 0), shear (N, in P) and torque (N m) of a
    /// contact and its displacement field.
    pub fn forces(
        &self,
        contact: &ContactEllipse,
        field: Option<&FieldFit>,
    ) -> (f64, Vector2<f64>, f64) {
        let (spread, shift, twist) = field.map_or((0.0, Vector2::zeros(), 0.0), |f| {
            (f.spread_m, f.shift_m, f.twist_m)
        });
        let normal = if contact.semi_minor_m >= self.saturated_half_width_m {
            self.saturated_offset_n + self.saturated_n_per_spread_m * spread
        } else {
            self.normal_offset_n
                + self.normal_n_per_area_m2 * contact.pressed_area_m2()
                + self.normal_n_per_spread_m * spread
        };
        (
            normal.max(0.0),
            shift * self.shear_n_per_shift_m,
            twist * self.torque_nm_per_twist_m,
        )
    }
}

/// How well the scales reproduce the calibration loads.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitReport {
    /// Loads with a detected contact the fit used.
    pub samples: usize,
    /// Root-mean-square error of the normal force, N.
    pub normal_rms_n: f64,
    /// Root-mean-square error of the shear vector, N.
    pub shear_rms_n: f64,
    /// Root-mean-square error of the torque, N m.
    pub torque_rms_nm: f64,
}

/// The part of a calibration kept in its JSON file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationParams {
    /// Which sensor this calibrates, free text.
    pub sensor: String,
    /// The reference frame's PNG, relative to the calibration file.
    pub reference_png: String,
    /// Contact and marker segmentation.
    pub segmentation: SegmentationParams,
    /// Marker detection and tracking.
    pub markers: MarkerParams,
    /// Shapes of the displacement patterns.
    pub field: FieldParams,
    /// Features to forces.
    pub scales: ForceScales,
    /// The fit's errors on the calibration loads.
    pub fit: FitReport,
}

/// A sensor's calibration: the reference frame (no contact) and its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The frame without contact, markers at rest.
    pub reference: RgbImage,
    /// Everything else, as kept in the file.
    pub params: CalibrationParams,
}

impl Calibration {
    /// A calibration with default parameters and unit scales around `reference`
    /// (the starting point of a fit).
    pub fn uncalibrated(reference: RgbImage, sensor: &str) -> Calibration {
        Calibration {
            reference,
            params: CalibrationParams {
                sensor: sensor.to_string(),
                reference_png: String::new(),
                segmentation: SegmentationParams::default(),
                markers: MarkerParams::default(),
                field: FieldParams::default(),
                scales: ForceScales::identity(),
                fit: FitReport::default(),
            },
        }
    }

    /// Writes the calibration to `path` (JSON) and its reference frame beside it
    /// (`<stem>.reference.png`).
    pub fn save(&self, path: &Path) -> Result<(), TactileError> {
        let file_error = |detail: String| TactileError::CalibrationFile {
            path: path.to_path_buf(),
            detail,
        };
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .ok_or_else(|| file_error("no file name".into()))?;
        let png_name = format!("{stem}.reference.png");
        let png_path = path.with_file_name(&png_name);
        self.reference.write(&png_path)?;
        let mut params = self.params.clone();
        params.reference_png = png_name;
        let json = serde_json::to_string_pretty(&params).map_err(|e| file_error(e.to_string()))?;
        std::fs::write(path, json).map_err(|e| file_error(e.to_string()))
    }

    /// Reads a calibration written by [`Calibration::save`].
    pub fn load(path: &Path) -> Result<Calibration, TactileError> {
        let file_error = |detail: String| TactileError::CalibrationFile {
            path: path.to_path_buf(),
            detail,
        };
        let json = std::fs::read_to_string(path).map_err(|e| file_error(e.to_string()))?;
        let params: CalibrationParams =
            serde_json::from_str(&json).map_err(|e| file_error(e.to_string()))?;
        let png_path: PathBuf = path.with_file_name(&params.reference_png);
        let reference = RgbImage::read(&png_path)?;
        Ok(Calibration { reference, params })
    }
}

/// A load the calibration rig applied, in P.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct KnownLoad {
    /// Normal force, N.
    pub normal_force_n: f64,
    /// Shear on the gel, N.
    pub shear_n: Vector2<f64>,
    /// Torque about the contact centre, N m, counter-clockwise on screen.
    pub torque_nm: f64,
}

/// One frame of a calibration run, in the order the sensor took them.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationSample {
    /// The frame.
    pub frame: RgbImage,
    /// The load applied when the frame was taken, or `None` for frames on the
    /// way to it (the pipeline tracks the markers through them; they do not
    /// enter the fit).
    pub load: Option<KnownLoad>,
}

/// What a loaded frame showed, before scaling.
struct Observation {
    contact: ContactEllipse,
    rest_m: Vec<Vector2<f64>>,
    displacement_m: Vec<Vector2<f64>>,
    load: KnownLoad,
}

/// The saturation half-width of a sensor whose imprint never stopped
/// widening in its calibration, m.
const NEVER_SATURATED_M: f64 = 1.0;
/// Imprints within this fraction of the widest calibration imprint count as
/// saturated, when at least `SATURATED_MIN_FRAMES` of them are.
const SATURATED_WIDTH_FRACTION: f64 = 0.97;
const SATURATED_MIN_FRAMES: usize = 3;

/// The half-width at which the calibration's imprints stopped widening.
fn saturated_half_width_m(observations: &[Observation]) -> f64 {
    let widest = observations
        .iter()
        .map(|o| o.contact.semi_minor_m)
        .fold(0.0, f64::max);
    let limit = SATURATED_WIDTH_FRACTION * widest;
    let at_limit = observations
        .iter()
        .filter(|o| o.contact.semi_minor_m >= limit)
        .count();
    if at_limit >= SATURATED_MIN_FRAMES {
        limit
    } else {
        NEVER_SATURATED_M
    }
}

/// Candidate kernel lengths the fit chooses from, m.
const KERNEL_LENGTHS_M: [f64; 7] = [0.001, 0.0015, 0.002, 0.003, 0.004, 0.005, 0.007];

/// Fits a calibration from frames of known loads: runs the pipeline over the
/// samples in order, then, for each candidate pair of kernel lengths, fits the
/// scales by least squares (normal force on contact area and spreading, shear
/// on shift, torque on twist) and keeps the pair with the smallest error
/// relative to full scale.
pub fn calibrate(
    reference: RgbImage,
    samples: &[CalibrationSample],
    sensor: &str,
) -> Result<Calibration, TactileError> {
    let mut calibration = Calibration::uncalibrated(reference, sensor);
    let mut pipeline = TactilePipeline::new(&calibration)?;
    let mut observations = Vec::new();
    for sample in samples {
        let measurement = pipeline.process(WIDTH as u32, HEIGHT as u32, sample.frame.data())?;
        let (Some(load), Some(contact)) = (sample.load, measurement.contact) else {
            continue;
        };
        let (rest_m, displacement_m) = pipeline.displacements_m();
        observations.push(Observation {
            contact,
            rest_m: rest_m.to_vec(),
            displacement_m: displacement_m.to_vec(),
            load,
        });
    }
    if observations.len() < 8 {
        return Err(TactileError::CalibrationFailed {
            detail: format!(
                "only {} loaded frames showed a contact; at least 8 are needed",
                observations.len()
            ),
        });
    }
    let mut best: Option<(f64, FieldParams, ForceScales, FitReport)> = None;
    for spread_length_m in KERNEL_LENGTHS_M {
        for shift_length_m in KERNEL_LENGTHS_M {
            let field = FieldParams {
                spread_length_m,
                shift_length_m,
            };
            let Some((scales, report)) = fit_scales(&observations, &field) else {
                continue;
            };
            let score = report.normal_rms_n / NORMAL_FORCE_FULL_SCALE_N
                + report.shear_rms_n / SHEAR_FULL_SCALE_N
                + report.torque_rms_nm / TORQUE_FULL_SCALE_NM;
            if best.as_ref().is_none_or(|b| score < b.0) {
                best = Some((score, field, scales, report));
            }
        }
    }
    let (_, field, scales, fit) = best.ok_or_else(|| TactileError::CalibrationFailed {
        detail: "the least-squares fit is singular for every kernel length".into(),
    })?;
    calibration.params.field = field;
    calibration.params.scales = scales;
    calibration.params.fit = fit;
    tracing::info!(?fit, ?field, "tactile calibration fitted");
    Ok(calibration)
}

/// Least-squares scales for one choice of kernel lengths, and their errors.
fn fit_scales(
    observations: &[Observation],
    field: &FieldParams,
) -> Option<(ForceScales, FitReport)> {
    let fits: Vec<FieldFit> = observations
        .iter()
        .map(|o| fit_field(&o.rest_m, &o.displacement_m, &o.contact, field))
        .collect::<Option<Vec<_>>>()?;
    let saturated = saturated_half_width_m(observations);
    // Normal, on the imprints that still widen: the pressed area alone,
    // through the origin (no area, no force). The spreading grows with the
    // force as well, but there it only repeats what the area says, with 5 to
    // 10 times its frame-to-frame noise (0.3 to 0.5 N at the spec's marker
    // jitter against 0.02 to 0.1 N), and a free offset is pulled by the
    // calibration's odd imprints (cut by the pad's edge, ends under markers)
    // to about -0.9 N on every ordinary grip. On all imprints: [1, spread
    // (mm)] -> N (the spreading grows with the force whatever the imprint),
    // in mm for conditioning; it serves the saturated ones.
    let (mut area_force, mut area_sq) = (0.0, 0.0);
    let mut sat_ata = Matrix2::<f64>::zeros();
    let mut sat_atb = Vector2::<f64>::zeros();
    let (mut shift_dot, mut shift_sq, mut twist_dot, mut twist_sq) = (0.0, 0.0, 0.0, 0.0);
    for (o, f) in observations.iter().zip(&fits) {
        if o.contact.semi_minor_m < saturated {
            let area_mm2 = o.contact.pressed_area_m2() * 1e6;
            area_force += area_mm2 * o.load.normal_force_n;
            area_sq += area_mm2 * area_mm2;
        }
        let row = Vector2::new(1.0, f.spread_m * 1e3);
        sat_ata += row * row.transpose();
        sat_atb += row * o.load.normal_force_n;
        shift_dot += f.shift_m.dot(&o.load.shear_n);
        shift_sq += f.shift_m.norm_squared();
        twist_dot += f.twist_m * o.load.torque_nm;
        twist_sq += f.twist_m * f.twist_m;
    }
    let by_spread = sat_ata.cholesky()?.solve(&sat_atb);
    if area_sq <= 0.0 {
        return None;
    }
    if shift_sq <= 0.0 || twist_sq <= 0.0 {
        return None;
    }
    let scales = ForceScales {
        normal_offset_n: 0.0,
        normal_n_per_area_m2: area_force / area_sq * 1e6,
        normal_n_per_spread_m: 0.0,
        saturated_half_width_m: saturated,
        saturated_offset_n: by_spread[0],
        saturated_n_per_spread_m: by_spread[1] * 1e3,
        shear_n_per_shift_m: shift_dot / shift_sq,
        torque_nm_per_twist_m: twist_dot / twist_sq,
    };
    let (mut en, mut es, mut et) = (0.0, 0.0, 0.0);
    for (o, f) in observations.iter().zip(&fits) {
        let (normal, shear, torque) = scales.forces(&o.contact, Some(f));
        en += (normal - o.load.normal_force_n).powi(2);
        es += (shear - o.load.shear_n).norm_squared();
        et += (torque - o.load.torque_nm).powi(2);
    }
    let n = observations.len() as f64;
    Some((
        scales,
        FitReport {
            samples: observations.len(),
            normal_rms_n: (en / n).sqrt(),
            shear_rms_n: (es / n).sqrt(),
            torque_rms_nm: (et / n).sqrt(),
        },
    ))
}
