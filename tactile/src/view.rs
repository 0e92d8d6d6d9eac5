//! What the pipeline sees, drawn on the frame, and its state as JSON: the
//! library side of `cablebt tactile view`.

use std::path::{Path, PathBuf};

use opencv::core::{Mat, Point, Point2f, RotatedRect, Scalar, Size, Size2f, Vec3b};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use crate::TactileError;
use crate::calibration::Calibration;
use crate::image::{HEIGHT, RgbImage, WIDTH, pad_m_to_pixel, write_rgb};
use crate::pipeline::{TactileMeasurement, TactilePipeline};
use cablebt_core::spec::tactile as spec;

/// One frame's tactile state, as `cablebt tactile view` prints it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateJson {
    /// The frame's file.
    pub frame: String,
    /// Whether the cable touches the pad.
    pub contact: bool,
    /// Contact centre in P, mm: origin at the image centre, x along the
    /// columns, y along the rows.
    pub contact_center_mm: [f64; 2],
    /// Major axis from +x toward +y, rad, in (-pi/2, pi/2].
    pub contact_angle_rad: f64,
    /// Contact area, mm^2.
    pub contact_area_mm2: f64,
    /// Normal force, N.
    pub normal_force_n: f64,
    /// Shear on the gel, N, in P.
    pub shear_n: [f64; 2],
    /// In-plane torque, N m, positive counter-clockwise as seen in the image.
    pub torque_nm: f64,
    /// Markers matched to the reference grid.
    pub markers_tracked: u32,
}

impl StateJson {
    /// The JSON state of a measurement of `frame`.
    pub fn new(frame: &str, m: &TactileMeasurement) -> StateJson {
        let (center, angle, area) = m.contact.map_or(([0.0, 0.0], 0.0, 0.0), |c| {
            (
                [c.center_m.x * 1e3, c.center_m.y * 1e3],
                c.angle_rad,
                c.area_m2() * 1e6,
            )
        });
        StateJson {
            frame: frame.to_string(),
            contact: m.contact.is_some(),
            contact_center_mm: center,
            contact_angle_rad: angle,
            contact_area_mm2: area,
            normal_force_n: m.normal_force_n,
            shear_n: [m.shear_n.x, m.shear_n.y],
            torque_nm: m.torque_nm,
            markers_tracked: m.markers_tracked,
        }
    }
}

/// The frames at `path`: the file itself, or the PNG files of a folder in name
/// order.
pub fn frame_paths(path: &Path) -> Result<Vec<PathBuf>, TactileError> {
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let entries = std::fs::read_dir(path).map_err(|e| TactileError::ImageFile {
        path: path.to_path_buf(),
        detail: e.to_string(),
    })?;
    let mut frames: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case("png"))
        })
        .collect();
    frames.sort();
    Ok(frames)
}

/// Runs the pipeline over `frames` in order (the markers tracked from one to
/// the next) with `calibration`, its reference replaced by `reference` when
/// given; draws each frame's view to `out` (a file for one frame, else a folder
/// that gets one PNG a frame, same names) and returns the states.
pub fn view_frames(
    frames: &[PathBuf],
    reference: Option<&Path>,
    calibration: &Calibration,
    out: &Path,
) -> Result<Vec<StateJson>, TactileError> {
    let mut calibration = calibration.clone();
    if let Some(reference) = reference {
        calibration.reference = RgbImage::read(reference)?;
    }
    let mut pipeline = TactilePipeline::new(&calibration)?;
    let many = frames.len() > 1 || out.is_dir();
    if many {
        std::fs::create_dir_all(out).map_err(|e| TactileError::ImageFile {
            path: out.to_path_buf(),
            detail: e.to_string(),
        })?;
    }
    let mut states = Vec::with_capacity(frames.len());
    for path in frames {
        let image = RgbImage::read(path)?;
        let measurement = pipeline.process(WIDTH as u32, HEIGHT as u32, image.data())?;
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("frame.png");
        let target = if many {
            out.join(name)
        } else {
            out.to_path_buf()
        };
        let drawn = draw_view(&image, &pipeline, &measurement)?;
        write_rgb(&target, &drawn, 2 * WIDTH, 2 * HEIGHT)?;
        states.push(StateJson::new(&path.display().to_string(), &measurement));
    }
    Ok(states)
}

/// Drawing scale of the view.
const SCALE: f64 = 2.0;
/// Marker arrows are drawn this many times their length.
const ARROW_GAIN: f64 = 3.0;

/// The frame at twice its size with the contact ellipse (green), its major axis,
/// marker displacement arrows (yellow, three times their length; lost markers
/// red) and the forces; RGB8, 640 x 480.
pub fn draw_view(
    image: &RgbImage,
    pipeline: &TactilePipeline,
    m: &TactileMeasurement,
) -> Result<Vec<u8>, TactileError> {
    let pixels: Vec<Vec3b> = image
        .data()
        .chunks_exact(3)
        .map(|p| Vec3b::from([p[0], p[1], p[2]]))
        .collect();
    let src = Mat::new_rows_cols_with_data(HEIGHT as i32, WIDTH as i32, &pixels)?;
    let mut canvas = Mat::default();
    imgproc::resize(
        &src,
        &mut canvas,
        Size::new(2 * WIDTH as i32, 2 * HEIGHT as i32),
        0.0,
        0.0,
        imgproc::INTER_NEAREST,
    )?;
    // Colours in RGB order (the canvas holds RGB).
    let green = Scalar::new(0.0, 220.0, 0.0, 0.0);
    let yellow = Scalar::new(255.0, 230.0, 0.0, 0.0);
    let red = Scalar::new(230.0, 0.0, 0.0, 0.0);
    let white = Scalar::new(255.0, 255.0, 255.0, 0.0);
    let at = |p: nalgebra::Vector2<f64>| {
        Point::new(
            ((p.x + 0.5) * SCALE).round() as i32,
            ((p.y + 0.5) * SCALE).round() as i32,
        )
    };
    let tracker = pipeline.tracker();
    for (rest, now) in tracker.rest_px().iter().zip(tracker.current_px()) {
        let Some(rest) = rest else { continue };
        match now {
            Some(now) => {
                let tip = rest + (now - rest) * ARROW_GAIN;
                imgproc::arrowed_line(
                    &mut canvas,
                    at(*rest),
                    at(tip),
                    yellow,
                    1,
                    imgproc::LINE_AA,
                    0,
                    0.3,
                )?;
            }
            None => {
                imgproc::circle(&mut canvas, at(*rest), 4, red, 1, imgproc::LINE_AA, 0)?;
            }
        }
    }
    if let Some(c) = &m.contact {
        let center = pad_m_to_pixel(&c.center_m);
        let a = c.semi_major_m / spec::M_PER_PX;
        let b = c.semi_minor_m / spec::M_PER_PX;
        let rect = RotatedRect::new(
            Point2f::new(
                ((center.x + 0.5) * SCALE) as f32,
                ((center.y + 0.5) * SCALE) as f32,
            ),
            Size2f::new((2.0 * a * SCALE) as f32, (2.0 * b * SCALE) as f32),
            c.angle_rad.to_degrees() as f32,
        )?;
        imgproc::ellipse_rotated_rect(&mut canvas, rect, green, 2, imgproc::LINE_AA)?;
        let axis = nalgebra::Vector2::new(c.angle_rad.cos(), c.angle_rad.sin()) * a;
        imgproc::line(
            &mut canvas,
            at(center - axis),
            at(center + axis),
            green,
            1,
            imgproc::LINE_AA,
            0,
        )?;
    }
    let lines = [
        format!(
            "contact {}  Fn {:.1} N  markers {}",
            if m.contact.is_some() { "yes" } else { "no" },
            m.normal_force_n,
            m.markers_tracked
        ),
        format!(
            "shear ({:+.2}, {:+.2}) N  torque {:+.4} N m",
            m.shear_n.x, m.shear_n.y, m.torque_nm
        ),
    ];
    for (i, line) in lines.iter().enumerate() {
        imgproc::put_text(
            &mut canvas,
            line,
            Point::new(8, 20 + 20 * i as i32),
            imgproc::FONT_HERSHEY_SIMPLEX,
            0.5,
            white,
            1,
            imgproc::LINE_AA,
            false,
        )?;
    }
    Ok(canvas.data_bytes()?.to_vec())
}
