//! A coloured point cloud: [`cablebt_cloud::Cloud`], shared with the
//! simulator's renderer and the real cell's camera.

pub use cablebt_cloud::Cloud;
