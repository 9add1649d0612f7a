//! kiln-bake: everything kiln does to meshes and textures except UV atlas generation.
//!
//! Mesh and image IO ([`io`]), the world-space [`mesh::Mesh`] and float [`image::Image`] types,
//! and the bakers, filters and encoders built on them. One concept per module; each module's doc
//! comment states what it computes, its conventions and the papers it follows.

pub mod ao;
pub mod bc;
pub mod dilate;
pub mod error;
pub mod image;
pub mod io;
pub mod mesh;
pub mod metrics;
pub mod mip;
pub mod normal;
pub mod normal_verify;
pub mod normals;
pub mod raster;
pub mod ray;
pub mod simd;
pub mod tangent;
pub mod terminator;
pub mod texture;
pub mod weld;

#[cfg(test)]
mod test_rng;

pub use error::{Error, Result};
pub use image::{ColorSpace, Image, Image8};
pub use mesh::Mesh;
pub use texture::{Texture, TextureFormat};
