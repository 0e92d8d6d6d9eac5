#![doc = include_str!("../README.md")]

//! The calibration bench for the simulated sensor: known loads pressed into a
//! simulated GelSight, and a sensor whose time and load the bench sets.
//!
//! Driving `GelSight::render` with known pad contacts is what a real
//! calibration rig does with a load cell and a cable-shaped indenter: the bench
//! knows the load because it applies it. The pipeline still sees only frames.

pub mod thresholds;

use std::sync::Arc;

use nalgebra::Vector2;
use parking_lot::Mutex;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use cablebt_core::spec::tactile as spec;
use cablebt_hw::{HwError, TactileFrame, TactileSensor};
use cablebt_sim::sensors::gelsight::{GelSight, GelSightStream};
use cablebt_sim::{PadContact, PadContactPoint, PadElementShape};

use cablebt_tactile::TactileError;
use cablebt_tactile::calibration::{
    Calibration, CalibrationSample, KnownLoad, NORMAL_FORCE_FULL_SCALE_N, SHEAR_FULL_SCALE_N,
    TORQUE_FULL_SCALE_NM, calibrate,
};
use cablebt_tactile::image::RgbImage;

/// A cable-shaped load on the pad: a straight piece of cable of `length_m`
/// through `center_m` along `angle_rad`, pressed with `normal_force_n`,
/// dragged with `shear_n` and twisted with `torque_nm` (tractions across the
/// cable growing linearly from its centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableLoad {
    /// Centre of the pressed piece in P, m.
    pub center_m: Vector2<f64>,
    /// Its direction, rad, from +x toward +y.
    pub angle_rad: f64,
    /// Length of cable carrying the load, m.
    pub length_m: f64,
    /// Total normal force, N.
    pub normal_force_n: f64,
    /// Total traction on the gel, N, in P.
    pub shear_n: Vector2<f64>,
    /// Torque about the centre, N m, counter-clockwise on screen.
    pub torque_nm: f64,
}

/// Contact elements a load is split into.
const ELEMENTS: usize = 9;

impl CableLoad {
    /// The pad contact: nine equal line elements along the part of the cable that
    /// lies on the pad (each standing for a ninth of it) (as the physics reports only what touches the pad),
    /// carrying the normal force and shear evenly and the torque as tractions
    /// across the cable growing linearly from the elements' centroid.
    pub fn pad_contact(&self) -> PadContact {
        let axis = Vector2::new(self.angle_rad.cos(), self.angle_rad.sin());
        // Counter-clockwise on screen at +axis is toward (axis.y, -axis.x).
        let ccw = Vector2::new(axis.y, -axis.x);
        let half = self.length_m / 2.0;
        let (from, to) = clip_to_pad(&self.center_m, &axis, -half, half);
        // Each element stands for one of nine equal cells of that part.
        let cell_m = (to - from) / ELEMENTS as f64;
        let offsets: Vec<f64> = (0..ELEMENTS)
            .map(|i| from + cell_m * (i as f64 + 0.5))
            .collect();
        let mean = offsets.iter().sum::<f64>() / ELEMENTS as f64;
        let sum_s2: f64 = offsets.iter().map(|s| (s - mean).powi(2)).sum();
        let n = ELEMENTS as f64;
        PadContact {
            points: offsets
                .iter()
                .map(|&s| PadContactPoint {
                    position_in_pad_m: self.center_m + axis * s,
                    normal_force_n: self.normal_force_n / n,
                    traction_n: self.shear_n / n
                        + if sum_s2 > 0.0 {
                            ccw * (self.torque_nm * (s - mean) / sum_s2)
                        } else {
                            Vector2::zeros()
                        },
                    shape: PadElementShape::Line {
                        axis_in_pad: axis,
                        half_length_m: 0.5 * cell_m,
                        max_half_width_m: 0.5
                            * cablebt_core::spec::cable::DIAMETER_M
                            * cablebt_core::spec::sim_model::GEL_IMPRINT_MAX_WIDTH_OVER_CABLE_DIAMETER,
                    },
                })
                .collect(),
        }
    }

    /// The same load scaled by `factor` (a press on its way to full load).
    pub fn scaled(&self, factor: f64) -> CableLoad {
        CableLoad {
            normal_force_n: self.normal_force_n * factor,
            shear_n: self.shear_n * factor,
            torque_nm: self.torque_nm * factor,
            ..*self
        }
    }

    /// A random load within the calibrated ranges: normal force up to full
    /// scale, shear up to full scale and 0.8 of the normal force (friction),
    /// torque up to full scale and 1.5 mm times the normal force, the cable
    /// within 3 mm (x) and 2 mm (y) of the pad's centre at any angle.
    pub fn random(rng: &mut impl Rng, min_normal_n: f64, length_m: f64) -> CableLoad {
        let normal = rng.random_range(min_normal_n..NORMAL_FORCE_FULL_SCALE_N);
        let shear_max = SHEAR_FULL_SCALE_N.min(0.8 * normal);
        let shear_dir: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let shear =
            Vector2::new(shear_dir.cos(), shear_dir.sin()) * rng.random_range(0.0..shear_max);
        let torque_max = TORQUE_FULL_SCALE_NM.min(0.0015 * normal);
        CableLoad {
            center_m: Vector2::new(
                rng.random_range(-0.003..0.003),
                rng.random_range(-0.002..0.002),
            ),
            angle_rad: rng.random_range(-std::f64::consts::FRAC_PI_2..std::f64::consts::FRAC_PI_2),
            length_m,
            normal_force_n: normal,
            shear_n: shear,
            torque_nm: rng.random_range(-torque_max..torque_max),
        }
    }

    /// The load as the calibration fit takes it.
    pub fn known(&self) -> KnownLoad {
        KnownLoad {
            normal_force_n: self.normal_force_n,
            shear_n: self.shear_n,
            torque_nm: self.torque_nm,
        }
    }
}

/// The part `[from, to]` of the line `center + axis * s` (s in `[s0, s1]`)
/// that lies on the pad.
fn clip_to_pad(center: &Vector2<f64>, axis: &Vector2<f64>, s0: f64, s1: f64) -> (f64, f64) {
    let half = Vector2::new(
        f64::from(spec::WIDTH_PX) * spec::M_PER_PX / 2.0,
        f64::from(spec::HEIGHT_PX) * spec::M_PER_PX / 2.0,
    );
    let (mut from, mut to) = (s0, s1);
    for (c, d, h) in [(center.x, axis.x, half.x), (center.y, axis.y, half.y)] {
        if d.abs() > 1e-12 {
            let (a, b) = ((-h - c) / d, (h - c) / d);
            from = from.max(a.min(b));
            to = to.min(a.max(b));
        }
    }
    if from > to { (0.0, 0.0) } else { (from, to) }
}

/// Loaded frames the simulated calibration fits.
const CALIBRATION_LOADS: usize = 160;
/// Frames averaged into the reference.
const REFERENCE_FRAMES: usize = 16;
/// Lengths of cable the bench's indenter loads, m: from a short press to a
/// cable across the whole pad.
const INDENTER_LENGTHS_M: std::ops::Range<f64> = 0.002..0.018;

/// A reference frame from a sensor's frames without contact: their mean.
pub fn reference_from(gelsight: &mut GelSight, frames: usize) -> Result<RgbImage, TactileError> {
    let images = (0..frames.max(1))
        .map(|_| {
            let (rgb, _) = gelsight.render(&PadContact::default(), 0.0);
            RgbImage::new(spec::WIDTH_PX, spec::HEIGHT_PX, rgb)
        })
        .collect::<Result<Vec<_>, _>>()?;
    RgbImage::mean_of(&images).ok_or_else(|| TactileError::CalibrationFailed {
        detail: "no reference frames".into(),
    })
}

/// Calibrates the simulated GelSight seeded with `seed`: a reference from 16
/// frames without contact, then 160 random cable loads (seeded by `seed`), each
/// pressed in three steps from zero and released, fitted by [`calibrate`].
pub fn calibrate_simulated(seed: u64) -> Result<Calibration, TactileError> {
    let mut gelsight = GelSight::new(seed);
    let reference = reference_from(&mut gelsight, REFERENCE_FRAMES)?;
    let mut rng = Pcg64::seed_from_u64(seed ^ 0x5eed_ca11);
    let mut samples = Vec::with_capacity(CALIBRATION_LOADS * 4);
    let frame = |gelsight: &mut GelSight, contact: &PadContact| {
        let (rgb, _) = gelsight.render(contact, 0.0);
        RgbImage::new(spec::WIDTH_PX, spec::HEIGHT_PX, rgb)
    };
    for _ in 0..CALIBRATION_LOADS {
        let length_m = rng.random_range(INDENTER_LENGTHS_M);
        let load = CableLoad::random(&mut rng, 2.0, length_m);
        for step in [1.0 / 3.0, 2.0 / 3.0] {
            samples.push(CalibrationSample {
                frame: frame(&mut gelsight, &load.scaled(step).pad_contact())?,
                load: None,
            });
        }
        samples.push(CalibrationSample {
            frame: frame(&mut gelsight, &load.pad_contact())?,
            load: Some(load.known()),
        });
        samples.push(CalibrationSample {
            frame: frame(&mut gelsight, &PadContact::default())?,
            load: None,
        });
    }
    calibrate(
        reference,
        &samples,
        &format!("simulated GelSight, seed {seed}"),
    )
}

/// A simulated GelSight on the bench: the bench moves time on and sets the
/// load; the sensor delivers frames as the real one does (60 Hz, 75 ms late).
pub struct BenchSensor {
    inner: Mutex<BenchState>,
}

struct BenchState {
    stream: GelSightStream,
    now_s: f64,
    capturing: bool,
}

impl BenchSensor {
    /// A bench sensor seeded with `seed`, its clock at `start_s`.
    pub fn new(seed: u64, start_s: f64) -> Arc<BenchSensor> {
        Arc::new(BenchSensor {
            inner: Mutex::new(BenchState {
                stream: GelSightStream::new(seed, start_s),
                now_s: start_s,
                capturing: true,
            }),
        })
    }

    /// Moves the bench's time to `now_s` with `contact` on the pad since the
    /// last call; captures the frames due on the way (each sees `contact`).
    pub fn advance(&self, now_s: f64, contact: &PadContact) {
        let mut state = self.inner.lock();
        while state.stream.next_capture_s() <= now_s {
            let t = state.stream.next_capture_s();
            if state.capturing {
                state.stream.capture_if_due(t, contact);
            } else {
                // Skip the tick: the camera is not imaging.
                state.stream.skip_capture();
            }
        }
        state.now_s = now_s;
    }

    /// Stops or restarts imaging (a sensor whose frames stop coming).
    pub fn set_capturing(&self, capturing: bool) {
        self.inner.lock().capturing = capturing;
    }
}

impl TactileSensor for BenchSensor {
    fn latest_frame(&self) -> Result<Option<TactileFrame>, HwError> {
        let mut state = self.inner.lock();
        let now_s = state.now_s;
        Ok(state.stream.latest_frame(now_s))
    }
}
