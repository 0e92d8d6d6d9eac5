//! How pixels map to rays, and the depth buffer the solids are cast into.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::query::Ray;

use cablebt_core::spec;

use super::solids::{Part, Solid};

/// How pixels map to rays in the viewer's frame V, whose z axis is the viewing
/// direction. Every ray has a direction with z = 1, so a hit's time of impact
/// is its depth along V's z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// A pinhole: rays from V's origin through pixel centres.
    Pinhole {
        /// Image width, px.
        width: u32,
        /// Image height, px.
        height: u32,
        /// Focal length, px (square pixels).
        focal_px: f64,
        /// Principal point, px from the left edge.
        cx: f64,
        /// Principal point, px from the top edge.
        cy: f64,
    },
    /// Parallel rays along V's z from the plane z = 0, pixel (i, j) at
    /// ((i + 0.5) s, (j + 0.5) s).
    Orthographic {
        /// Image width, px.
        width: u32,
        /// Image height, px.
        height: u32,
        /// Pixel size s, m.
        m_per_px: f64,
    },
}

impl Projection {
    /// The simulated Azure Kinect in NFOV unbinned mode.
    pub fn kinect_nfov() -> Self {
        let (w, h) = (spec::kinect::WIDTH_PX, spec::kinect::HEIGHT_PX);
        Self::Pinhole {
            width: w,
            height: h,
            focal_px: spec::kinect_model::FOCAL_LENGTH_PX,
            cx: 0.5 * f64::from(w),
            cy: 0.5 * f64::from(h),
        }
    }

    /// Image size, px.
    pub fn size(&self) -> (u32, u32) {
        match *self {
            Self::Pinhole { width, height, .. } | Self::Orthographic { width, height, .. } => {
                (width, height)
            }
        }
    }

    /// The ray of pixel (i, j) in V: origin and direction (z = 1).
    pub fn ray(&self, i: u32, j: u32) -> (Point3<f64>, Vector3<f64>) {
        let (u, v) = (f64::from(i) + 0.5, f64::from(j) + 0.5);
        match *self {
            Self::Pinhole {
                focal_px, cx, cy, ..
            } => (
                Point3::origin(),
                Vector3::new((u - cx) / focal_px, (v - cy) / focal_px, 1.0),
            ),
            Self::Orthographic { m_per_px, .. } => {
                (Point3::new(u * m_per_px, v * m_per_px, 0.0), Vector3::z())
            }
        }
    }

    /// Pixels whose centres may see a box given in V: (i0, i1, j0, j1), inclusive,
    /// or `None` when none can.
    fn pixel_rect(&self, aabb: &Aabb) -> Option<(u32, u32, u32, u32)> {
        let (width, height) = self.size();
        let (umin, umax, vmin, vmax) = match *self {
            Self::Pinhole {
                focal_px, cx, cy, ..
            } => {
                if aabb.maxs.z <= 1e-6 {
                    return None;
                }
                if aabb.mins.z <= 1e-3 {
                    (
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                    )
                } else {
                    let zs = [aabb.mins.z, aabb.maxs.z];
                    let us = zs
                        .iter()
                        .flat_map(|z| [aabb.mins.x / z, aabb.maxs.x / z])
                        .map(|t| focal_px * t + cx);
                    let vs = zs
                        .iter()
                        .flat_map(|z| [aabb.mins.y / z, aabb.maxs.y / z])
                        .map(|t| focal_px * t + cy);
                    let (umin, umax) = min_max(us);
                    let (vmin, vmax) = min_max(vs);
                    (umin, umax, vmin, vmax)
                }
            }
            Self::Orthographic { m_per_px, .. } => {
                if aabb.maxs.z <= 0.0 {
                    return None;
                }
                (
                    aabb.mins.x / m_per_px,
                    aabb.maxs.x / m_per_px,
                    aabb.mins.y / m_per_px,
                    aabb.maxs.y / m_per_px,
                )
            }
        };
        let range = |lo: f64, hi: f64, n: u32| -> Option<(u32, u32)> {
            let first = (lo - 0.5).ceil().max(0.0);
            let last = (hi - 0.5).floor().min(f64::from(n) - 1.0);
            // Both are whole numbers inside [0, n - 1] here, so the casts are exact.
            (first <= last).then_some((first as u32, last as u32))
        };
        let (i0, i1) = range(umin, umax, width)?;
        let (j0, j1) = range(vmin, vmax, height)?;
        Some((i0, i1, j0, j1))
    }
}

fn min_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// A depth buffer: the nearest hit of each pixel's ray, noise free.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Depth along the viewer's z of each pixel, row-major, m; infinite where the
    /// ray hits nothing.
    pub depth_m: Vec<f64>,
    /// Colour of what each pixel sees.
    pub colour: Vec<[u8; 3]>,
    /// What each pixel sees (`None` for nothing).
    pub part: Vec<Option<Part>>,
}

impl DepthImage {
    /// An image that sees nothing.
    pub fn empty(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            depth_m: vec![f64::INFINITY; n],
            colour: vec![[0, 0, 0]; n],
            part: vec![None; n],
        }
    }

    /// Casts the pixels each solid may cover against it, keeping the nearest hit.
    /// `viewer_from_board` maps B into the viewer's frame.
    pub fn splat(
        &mut self,
        projection: &Projection,
        viewer_from_board: &Isometry3<f64>,
        solids: &[Solid],
    ) {
        for solid in solids {
            let viewer_from_solid = viewer_from_board * solid.board_from_solid;
            let aabb = solid.shape.shape().compute_aabb(&viewer_from_solid);
            let Some((i0, i1, j0, j1)) = projection.pixel_rect(&aabb) else {
                continue;
            };
            let solid_from_viewer = viewer_from_solid.inverse();
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let index = j as usize * self.width as usize + i as usize;
                    let (origin, dir) = projection.ray(i, j);
                    let local = Ray::new(solid_from_viewer * origin, solid_from_viewer * dir);
                    let best = self.depth_m[index].min(spec::kinect_model::MAX_RANGE_M * 2.0);
                    if let Some(toi) = solid.shape.cast_local(&local, best)
                        && toi < self.depth_m[index]
                    {
                        self.depth_m[index] = toi;
                        self.colour[index] = solid.colour;
                        self.part[index] = Some(solid.part);
                    }
                }
            }
        }
    }
}
