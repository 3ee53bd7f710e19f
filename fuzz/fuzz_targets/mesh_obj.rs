//! OBJ mesh files (no material library: the folder holds none), and
//! intersecting the meshes that result.
#![no_main]

use libfuzzer_sys::fuzz_target;
use stochray::geometry::mesh::obj;
use stochray::geometry::Mesh;
use stochray::math::{Ray, Vec3};

fuzz_target!(|data: &[u8]| {
    let Ok((parts, _)) = obj::read(data, std::path::Path::new("/nonexistent")) else {
        return;
    };
    for part in parts {
        // What the reader accepts has valid indices (the builder relies on it).
        if let Err(message) = part.mesh.check_indices() {
            panic!("the reader accepted bad indices: {message}");
        }
        let Some(bounds) = part.mesh.bounds() else {
            continue;
        };
        let Ok((Some(mesh), _)) = Mesh::new(part.mesh) else {
            continue;
        };
        // Rays at the box's centre from a few sides: a hit lies in the interval.
        let center = bounds.min * 0.5 + bounds.max * 0.5;
        for direction in [Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.3, 0.2, -1.0), Vec3::X] {
            let ray = Ray::new(center - direction * 1e3, direction);
            if let Some(hit) = mesh.intersect(&ray, 0.0, f32::INFINITY) {
                assert!(hit.t >= 0.0, "hit behind the ray: {}", hit.t);
                let _ = mesh.hit_geometry(&ray, &hit);
            }
        }
    }
});
