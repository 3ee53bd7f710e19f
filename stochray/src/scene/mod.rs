//! The scene: its plain description, and the render-ready form the builder makes of it.

pub mod animation;
mod builder;
pub mod description;
mod fingerprint;
pub mod model;
mod rayshade_boxes;
mod rayshade_sizes;
mod work;

pub use builder::{build, build_frame};
pub use fingerprint::{fingerprint, fingerprint_with, FileDigests, Fingerprint, ENCODING_VERSION};

use crate::accel::Accelerator;
use crate::light::Light;
use crate::math::{Color, Vec3};
use crate::render::Camera;
use crate::scene::description::RenderSettings;
use crate::shading::{Atmosphere, Surface};
use crate::texture::Texture;

/// What a hit shape looks like: a surface and the textures that vary it.
pub struct Material {
    pub surface: Surface,
    pub textures: Vec<Texture>,
}

impl Material {
    /// Blocks shadow rays outright (Rayshade tests the untextured transparency).
    pub fn is_opaque(&self) -> bool {
        self.surface.transp <= TRANSPARENCY_EPSILON
    }
}

/// Rayshade's EPSILON for "is this surface transparent at all".
pub const TRANSPARENCY_EPSILON: f32 = 1e-5;

/// The immutable, render-ready scene. Built once, shared by every thread.
pub struct Scene {
    pub camera: Camera,
    pub settings: RenderSettings,
    pub ambient: Color,
    pub lights: Vec<Light>,
    pub geometry: Accelerator,
    pub materials: Vec<Material>,
    /// Material of each shape, in the order of `geometry.shapes()`.
    pub shape_material: Vec<u32>,
    /// True if shadow rays must look through shapes that let light through:
    /// there are such shapes, and `shadowtransp` is on (Rayshade's default).
    pub has_transparency: bool,
    /// The top medium's index and effects (`atmosphere`).
    pub atmosphere: Atmosphere,
    /// The description's point the scene's coordinates are measured from:
    /// a scene position `p` is the description's `p + origin` (see the
    /// builder's `world_origin`).
    pub origin: Vec3,
    /// The least scale of secondary rays' offsets (`math::offset_scale`): 1,
    /// or the scene's own size when everything in it, the eye too, lies within
    /// a unit of the origin.
    pub offset_scale: f32,
}

impl Scene {
    #[inline]
    pub fn material_of(&self, shape: u32) -> &Material {
        &self.materials[self.shape_material[shape as usize] as usize]
    }
}
