//! A Rayshade surface: the coefficients of its shading model (User's Guide ch. 5),
//! plus stochray's distribution extensions `glossy` and `frosted`. The
//! coefficients are plain data of the scene description, shaded as they are.

use crate::math::Color;
pub use crate::scene::description::{Surface, DEFAULT_PHONG_EXPONENT};

impl Surface {
    /// The exponent of the glossy reflection lobe, if the surface is glossy.
    pub fn gloss_exponent(&self) -> Option<f32> {
        self.glossy.map(|e| e.unwrap_or(self.specpow))
    }
}

/// Rayshade's `DefaultSurface` (`surfdef.c`): the surface of an object for
/// which neither it nor any enclosing object names one.
pub fn rayshade_default_surface() -> Surface {
    Surface {
        ambient: Color::splat(0.1),
        diffuse: Color::splat(0.6),
        specular: Color::splat(0.5),
        specpow: 12.0,
        translu_exponent: 12.0,
        ..Surface::default()
    }
}
