//! stochray: a Cook-style distribution ray tracer that reads the Rayshade 4.0 scene language.
//!
//! The pipeline, one module a stage (see `docs/ARCHITECTURE.md`):
//! [`lang`] (Rayshade text → [`scene::description`]) → [`scene`] (the builder) →
//! [`geometry`] and [`accel`] (primitives and the BVH) → [`sampling`] (strata and
//! warps) → [`light`], [`texture`], [`shading`] (the illumination model) →
//! [`render`] (cameras, tiles, threads) → [`image_io`] (files).

pub mod error;
pub mod math;
pub mod scene;
pub mod shading;

pub use error::{Error, Result, SourceLocation, Warning};
