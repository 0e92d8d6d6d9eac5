//! The sensors: GelSight frames synthesised from the pad's contact, Azure Kinect
//! point clouds ray-cast from the scene, PLY files and rendered scene folders.

pub mod camera;
pub mod gelsight;
pub mod ply;
pub mod render;
