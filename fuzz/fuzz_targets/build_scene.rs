//! Parse + scene builder + a tiny render: arbitrary text to pixels.
//!
//! The description's render settings are replaced by a 32×32 image at one
//! sample per pixel and a ray-tree depth of 2 or 3 (so reflected and refracted
//! rays are traced and shaded through every aggregate), and scenes of more than `MAX_PRIMITIVES`
//! primitives are skipped (the command line refuses scenes that exceed its
//! memory limit before building; the fuzzer need not rediscover that big scenes
//! are slow). Every pixel of what renders must be finite.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use stochray::lang::{parse_str_with_reader, ParseOptions};
use stochray::render::{render, RenderConfig};
use stochray::scene::description::{ObjectDesc, ShapeDesc};

#[path = "common/mod.rs"]
mod common;

const MAX_PRIMITIVES: usize = 5_000;

/// Primitives an object expands to, counting stops once past `limit`.
fn primitives_up_to(object: &ObjectDesc, limit: usize) -> usize {
    match &object.shape {
        ShapeDesc::List { children, .. } | ShapeDesc::Csg { children, .. } => {
            let mut total = 0;
            for child in children {
                total += primitives_up_to(child, limit.saturating_sub(total));
                if total > limit {
                    break;
                }
            }
            total
        }
        ShapeDesc::Instance { object, .. } => primitives_up_to(object, limit),
        _ => 1,
    }
}

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let Ok(mut desc) = parse_str_with_reader(
        &text,
        "fuzz.ray",
        Path::new(""),
        &ParseOptions::default(),
        common::memory_files(),
    ) else {
        return;
    };
    let mut total = 0;
    for object in &desc.objects {
        total += primitives_up_to(object, MAX_PRIMITIVES - total.min(MAX_PRIMITIVES));
        if total > MAX_PRIMITIVES {
            return;
        }
    }
    desc.render.width = 32;
    desc.render.height = 32;
    desc.render.samples = 1;
    desc.render.max_depth = desc.render.max_depth.clamp(2, 3);
    let Ok((scene, _warnings)) = stochray::scene::build(&desc) else {
        return;
    };
    let config = RenderConfig {
        threads: 1,
        ..RenderConfig::default()
    };
    let Ok(output) = render(&scene, &config, &|_| {}) else {
        return;
    };
    for (i, pixel) in output.image.pixels.iter().enumerate() {
        assert!(
            pixel.x.is_finite() && pixel.y.is_finite() && pixel.z.is_finite(),
            "pixel {i} is {pixel:?}"
        );
    }
});
