//! A Rayshade surface: the coefficients of its shading model (User's Guide ch. 5),
//! plus stochray's distribution extensions `glossy` and `frosted`.

use crate::math::Color;

/// Rayshade's default Phong exponent for `specpow` and `translu`'s exponent.
pub const DEFAULT_PHONG_EXPONENT: f32 = 15.0;

#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    pub ambient: Color,
    pub diffuse: Color,
    pub specular: Color,
    /// Phong exponent of the specular highlight (`specpow`).
    pub specpow: f32,
    /// Fraction of `specular` that is mirror-reflected (`reflect`).
    pub reflect: f32,
    /// Fraction of light transmitted by refraction (`transp`).
    pub transp: f32,
    /// Filter colour of transmitted light (`body`).
    pub body: Color,
    /// Index of refraction (`index`).
    pub index: f32,
    /// Fraction of light from behind the surface that is diffusely transmitted.
    pub translucency: f32,
    /// Diffuse colour for light from behind the surface (`translu`'s colour).
    pub translu_color: Color,
    /// Phong exponent for light from behind the surface (`translu`'s exponent).
    pub translu_exponent: f32,
    /// Transmission per unit distance inside the body (`extinct`): light that
    /// travels `d` inside is scaled by `statten^d` (1 = no attenuation).
    pub statten: f32,
    /// `noshadow`: points on this surface are never in shadow (no shadow rays are cast from it).
    pub noshadow: bool,
    /// `glossy [E]`: reflected rays follow a Phong lobe of this exponent about the
    /// mirror direction. `Some(None)` means "use `specpow`".
    pub glossy: Option<Option<f32>>,
    /// `frosted E`: refracted rays follow a Phong lobe of this exponent about the
    /// refracted direction.
    pub frosted: Option<f32>,
}

impl Default for Surface {
    /// Rayshade's `SurfaceCreate`: everything black and zero, except a white body,
    /// index 1, no attenuation and the default exponents.
    fn default() -> Surface {
        Surface {
            ambient: Color::ZERO,
            diffuse: Color::ZERO,
            specular: Color::ZERO,
            specpow: DEFAULT_PHONG_EXPONENT,
            reflect: 0.0,
            transp: 0.0,
            body: Color::ONE,
            index: 1.0,
            translucency: 0.0,
            translu_color: Color::ZERO,
            translu_exponent: DEFAULT_PHONG_EXPONENT,
            statten: 1.0,
            noshadow: false,
            glossy: None,
            frosted: None,
        }
    }
}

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
