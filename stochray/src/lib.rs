//! stochray: a Cook-style distribution ray tracer that reads the Rayshade 4.0 scene language.
//!
//! The pipeline, one module a stage (see `docs/ARCHITECTURE.md`):
//! [`lang`] (Rayshade text → [`scene::description`]) → [`scene`] (the builder) →
//! [`geometry`] and [`accel`] (primitives and the BVH) → [`sampling`] (strata and
//! warps) → [`light`], [`texture`], [`shading`] (the illumination model) →
//! [`render`] (cameras, tiles, threads) → [`image_io`] (files); [`job`] is
//! one whole render request on top of them, what every front end calls.

pub mod accel;
pub mod denoise;
pub mod error;
pub mod files;
pub mod geometry;
pub mod image_io;
pub mod job;
pub mod lang;
pub mod light;
pub mod math;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod shading;
pub mod texture;

pub use error::{Error, Result, SourceLocation, Warning};
