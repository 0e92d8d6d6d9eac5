//! RGB8 frames, the pad's pixel geometry, and PNG files.

use std::path::Path;

use nalgebra::Vector2;
use opencv::core::{Mat, Vec3b, Vector};
use opencv::prelude::*;

use cablebt_core::spec::tactile as spec;

use crate::TactileError;

/// Frame width, px.
pub const WIDTH: usize = spec::WIDTH_PX as usize;
/// Frame height, px.
pub const HEIGHT: usize = spec::HEIGHT_PX as usize;
/// Pixels in a frame.
pub const PIXELS: usize = WIDTH * HEIGHT;

/// One RGB8 GelSight image, 320 x 240, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    data: Vec<u8>,
}

impl RgbImage {
    /// Wraps `width * height * 3` bytes of RGB8; refuses any other size than the
    /// sensor's 320 x 240.
    pub fn new(width: u32, height: u32, data: Vec<u8>) -> Result<RgbImage, TactileError> {
        check_size(width, height, data.len())?;
        Ok(RgbImage { data })
    }

    /// The bytes, RGB8 row-major.
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    /// Mutable bytes, RGB8 row-major.
    pub fn data_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// The pixel-wise mean of several images (a reference frame from a few
    /// frames without contact, with less noise than any one of them).
    pub fn mean_of(images: &[RgbImage]) -> Option<RgbImage> {
        let first = images.first()?;
        let mut sum = vec![0u32; first.data.len()];
        for image in images {
            for (s, v) in sum.iter_mut().zip(&image.data) {
                *s += u32::from(*v);
            }
        }
        let n = images.len() as u32;
        Some(RgbImage {
            data: sum.iter().map(|s| ((s + n / 2) / n) as u8).collect(),
        })
    }

    /// Reads a PNG (or any format OpenCV reads) of the sensor's size.
    pub fn read(path: &Path) -> Result<RgbImage, TactileError> {
        let file_error = |detail: String| TactileError::ImageFile {
            path: path.to_path_buf(),
            detail,
        };
        let name = path
            .to_str()
            .ok_or_else(|| file_error("path is not UTF-8".into()))?;
        let bgr = opencv::imgcodecs::imread(name, opencv::imgcodecs::IMREAD_COLOR)?;
        if bgr.empty() {
            return Err(file_error("cannot read the image".into()));
        }
        let width = bgr.cols() as u32;
        let height = bgr.rows() as u32;
        let continuous = bgr.try_clone()?;
        let pixels = continuous.data_typed::<Vec3b>()?;
        let data = pixels.iter().flat_map(|p| [p[2], p[1], p[0]]).collect();
        RgbImage::new(width, height, data)
    }

    /// Writes the image as a PNG.
    pub fn write(&self, path: &Path) -> Result<(), TactileError> {
        write_rgb(path, &self.data, WIDTH, HEIGHT)
    }
}

/// Refuses a buffer that is not a 320 x 240 RGB8 frame.
pub fn check_size(width: u32, height: u32, bytes: usize) -> Result<(), TactileError> {
    if width != spec::WIDTH_PX || height != spec::HEIGHT_PX || bytes != PIXELS * 3 {
        return Err(TactileError::ImageSize {
            width,
            height,
            bytes,
            expected_width: spec::WIDTH_PX,
            expected_height: spec::HEIGHT_PX,
        });
    }
    Ok(())
}

/// Writes RGB8 bytes of any size as an image file (PNG by its extension).
pub(crate) fn write_rgb(
    path: &Path,
    rgb: &[u8],
    width: usize,
    height: usize,
) -> Result<(), TactileError> {
    let file_error = |detail: String| TactileError::ImageFile {
        path: path.to_path_buf(),
        detail,
    };
    let name = path
        .to_str()
        .ok_or_else(|| file_error("path is not UTF-8".into()))?;
    let bgr: Vec<Vec3b> = rgb
        .chunks_exact(3)
        .map(|p| Vec3b::from([p[2], p[1], p[0]]))
        .collect();
    let mat = Mat::new_rows_cols_with_data(height as i32, width as i32, &bgr)?;
    if !opencv::imgcodecs::imwrite(name, &mat, &Vector::new())? {
        return Err(file_error("OpenCV could not write the image".into()));
    }
    Ok(())
}

/// The point in the pad frame P, m, at pixel coordinates (column, row; pixel
/// centres at integers): the origin is the image centre, x along the columns,
/// y along the rows.
pub fn pixel_to_pad_m(pixel: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(
        (pixel.x - (WIDTH as f64 - 1.0) / 2.0) * spec::M_PER_PX,
        (pixel.y - (HEIGHT as f64 - 1.0) / 2.0) * spec::M_PER_PX,
    )
}

/// Pixel coordinates (column, row) of a point in P, m.
pub fn pad_m_to_pixel(point_m: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(
        point_m.x / spec::M_PER_PX + (WIDTH as f64 - 1.0) / 2.0,
        point_m.y / spec::M_PER_PX + (HEIGHT as f64 - 1.0) / 2.0,
    )
}

/// An axis angle (defined modulo pi) brought into (-pi/2, pi/2].
pub fn normalize_axis_angle(angle_rad: f64) -> f64 {
    use std::f64::consts::PI;
    let mut a = angle_rad % PI;
    if a <= -PI / 2.0 {
        a += PI;
    } else if a > PI / 2.0 {
        a -= PI;
    }
    a
}
