//! The scene: its plain description, and the render-ready form the builder makes of it.

pub mod animation;
mod builder;
pub mod description;
pub mod model;

pub use builder::{build, build_frame};

use crate::accel::Accelerator;
use crate::light::Light;
use crate::math::{Color, Vec3};
use crate::render::Camera;
use crate::scene::description::RenderSettings;
use crate::shading::{Atmosphere, Surface};
use crate::texture::Texture;

/// A fingerprint of everything that decides a render's sample values: the
/// whole description (with its render settings) and `options` (seed, sampler,
/// ... as the caller spells them). Parts of one render share it; `stochray
/// merge` refuses parts whose fingerprints differ. FNV-1a over the
/// description's debug form, each named object's body written once:
/// stable from run to run of one build.
pub fn fingerprint(desc: &description::SceneDescription, options: &str) -> u64 {
    use std::fmt::Write;
    // The debug form is hashed as it is written, never held whole: for a
    // million triangles it would be most of a gigabyte.
    let mut hasher = Fnv1a(0xcbf2_9ce4_8422_2325);
    let d = desc;
    write!(
        hasher,
        "{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|",
        d.camera, d.render, d.ambient, d.lights, d.surfaces, d.atmosphere, d.animation, d.image
    )
    .expect("hashing never fails");
    hash_objects(&mut hasher, &desc.objects);
    write!(hasher, "|{options}").expect("hashing never fails");
    hasher.0
}

/// Hashes the object tree without expanding shared bodies: a named object's
/// body is hashed where it is first instanced and stands as its number
/// after, so a graph of instances that doubles at each level costs its size,
/// not 2^depth; and with an explicit stack, so no nesting overflows it.
fn hash_objects(hasher: &mut Fnv1a, objects: &[description::ObjectDesc]) {
    use description::ShapeDesc;
    use std::fmt::Write;
    let mut bodies: std::collections::HashMap<*const description::ObjectDesc, usize> =
        std::collections::HashMap::new();
    // `None` closes an aggregate.
    let mut pending: Vec<Option<&description::ObjectDesc>> = Vec::new();
    pending.extend(objects.iter().rev().map(Some));
    while let Some(entry) = pending.pop() {
        let Some(object) = entry else {
            let _ = hasher.write_str(")");
            continue;
        };
        let _ = write!(
            hasher,
            "[{:?} {:?} {:?} {:?} {:?} {:?}]",
            object.surface,
            object.textures,
            object.transform,
            object.motion,
            object.texture_transforms,
            object.location
        );
        match &object.shape {
            ShapeDesc::List { children } => {
                let _ = hasher.write_str("list(");
                pending.push(None);
                pending.extend(children.iter().rev().map(Some));
            }
            ShapeDesc::Csg {
                operation,
                children,
            } => {
                let _ = write!(hasher, "{operation:?}(");
                pending.push(None);
                pending.extend(children.iter().rev().map(Some));
            }
            ShapeDesc::Instance { name, object: body } => {
                let next = bodies.len();
                match bodies.entry(std::sync::Arc::as_ptr(body)) {
                    std::collections::hash_map::Entry::Occupied(known) => {
                        let _ = write!(hasher, "instance {name} #{}", known.get());
                    }
                    std::collections::hash_map::Entry::Vacant(slot) => {
                        slot.insert(next);
                        let _ = write!(hasher, "instance {name} #{next}(");
                        pending.push(None);
                        pending.push(Some(body));
                    }
                }
            }
            shape => {
                let _ = write!(hasher, "{shape:?}");
            }
        }
    }
}

/// FNV-1a over the bytes written to it.
struct Fnv1a(u64);

impl std::fmt::Write for Fnv1a {
    fn write_str(&mut self, text: &str) -> std::fmt::Result {
        self.0 = text.bytes().fold(self.0, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
        Ok(())
    }
}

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
}

impl Scene {
    #[inline]
    pub fn material_of(&self, shape: u32) -> &Material {
        &self.materials[self.shape_material[shape as usize] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// FNV-1a of the whole text, the definition the fingerprint must keep.
    fn fnv1a_of_text(text: &str) -> u64 {
        text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        })
    }

    fn parse(source: &str) -> description::SceneDescription {
        crate::lang::parse_str(source, "a.ray", std::path::Path::new("")).unwrap()
    }

    #[test]
    fn fingerprint_is_stable_and_sees_every_change() {
        let scene = "sphere 1 0 0 0\ntriangle 0 0 0 1 0 0 0 1 0\n";
        let print = fingerprint(&parse(scene), "seed 3");
        assert_eq!(fingerprint(&parse(scene), "seed 3"), print);
        assert_ne!(fingerprint(&parse(scene), "seed 4"), print);
        let moved = "sphere 1 0 0 0.5\ntriangle 0 0 0 1 0 0 0 1 0\n";
        assert_ne!(fingerprint(&parse(moved), "seed 3"), print);
    }

    /// A graph of named objects that doubles at each level is hashed once per
    /// body: 40 levels would be 2^40 spheres expanded, yet it takes no time,
    /// and a change deep inside still changes the fingerprint.
    #[test]
    fn shared_bodies_are_hashed_once_but_still_counted() {
        let graph = |radius: &str| {
            let mut text = format!("name b0 sphere {radius} 0 0 0\n");
            for i in 1..=40 {
                text.push_str(&format!(
                    "name b{i} list object b{} object b{} end\n",
                    i - 1,
                    i - 1
                ));
            }
            text + "object b40\n"
        };
        let start = std::time::Instant::now();
        let print = fingerprint(&parse(&graph("1")), "");
        assert!(start.elapsed().as_secs_f64() < 5.0);
        assert_ne!(fingerprint(&parse(&graph("2")), ""), print);
        assert_eq!(fingerprint(&parse(&graph("1")), ""), print);
    }

    #[test]
    fn fnv1a_matches_published_test_vectors() {
        // From the FNV reference test suite (Fowler, Noll, Vo).
        assert_eq!(fnv1a_of_text(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a_of_text("a"), 0xaf63_dc4c_8601_ec8c);
        let mut hasher = Fnv1a(0xcbf2_9ce4_8422_2325);
        std::fmt::Write::write_str(&mut hasher, "a").unwrap();
        assert_eq!(hasher.0, 0xaf63_dc4c_8601_ec8c);
    }
}
