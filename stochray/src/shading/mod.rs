//! Shading: surfaces and Rayshade's illumination model.

mod surface;

pub use surface::{Surface, DEFAULT_PHONG_EXPONENT};
