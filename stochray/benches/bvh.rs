//! Rays per second through the accelerator, single-threaded.
//!
//! `cargo bench -p stochray --bench bvh`; each case runs a few seconds. Criterion
//! reports throughput in rays (elements) per second.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use stochray::accel::Accelerator;
use stochray::geometry::{Plane, Shape, Sphere, Triangle};
use stochray::math::{Ray, Vec3};

/// SplitMix64, so the scenes are the same on every run.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 40) as f32 / (1u64 << 24) as f32)
    }

    fn point(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(
            self.uniform(lo, hi),
            self.uniform(lo, hi),
            self.uniform(lo, hi),
        )
    }
}

/// 10 000 triangles about 0.1 across, scattered through [-1, 1]³.
fn triangle_soup() -> Vec<Shape> {
    let mut rng = Rng(1);
    let mut shapes = Vec::new();
    while shapes.len() < 10_000 {
        let a = rng.point(-1.0, 1.0);
        let tri = Triangle::new(
            [a, a + rng.point(-0.1, 0.1), a + rng.point(-0.1, 0.1)],
            None,
            None,
        );
        if let Ok(t) = tri {
            shapes.push(Shape::Triangle(t));
        }
    }
    shapes
}

/// A seed-like scene: a ground plane, one huge ground triangle, 30 spheres on it.
fn spheres_on_ground() -> Vec<Shape> {
    let mut rng = Rng(2);
    let mut shapes = vec![
        Shape::Plane(Plane::new(Vec3::new(0.0, 0.0, -1.0), Vec3::Z).unwrap()),
        Shape::Triangle(
            Triangle::new(
                [
                    Vec3::new(-1e4, -1e4, 0.0),
                    Vec3::new(1e4, -1e4, 0.0),
                    Vec3::new(0.0, 1e4, 0.0),
                ],
                None,
                None,
            )
            .unwrap(),
        ),
    ];
    for _ in 0..30 {
        let r = rng.uniform(0.1, 0.3);
        let c = Vec3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), r);
        shapes.push(Shape::Sphere(Sphere::new(c, r).unwrap()));
    }
    shapes
}

/// A 64 × 64 pinhole camera at `eye` looking at the origin.
fn camera_rays(eye: Vec3) -> Vec<Ray> {
    let forward = (-eye).normalize();
    let right = forward.cross(Vec3::Z).normalize();
    let up = right.cross(forward);
    let mut rays = Vec::new();
    for j in 0..64 {
        for i in 0..64 {
            let (x, y) = ((i as f32 + 0.5) / 32.0 - 1.0, (j as f32 + 0.5) / 32.0 - 1.0);
            let dir = forward + right * (0.45 * x) + up * (0.45 * y);
            rays.push(Ray::new(eye, dir.normalize()));
        }
    }
    rays
}

fn bench_scene(c: &mut Criterion, name: &str, shapes: Vec<Shape>, eye: Vec3) {
    let accel = Accelerator::new(shapes);
    let rays = camera_rays(eye);
    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(rays.len() as u64));
    group.bench_function("closest_hit", |b| {
        b.iter(|| {
            let mut hits = 0u32;
            for ray in &rays {
                hits += accel
                    .closest_hit(black_box(ray), 1e-4, f32::INFINITY)
                    .is_some() as u32;
            }
            hits
        })
    });
    group.bench_function("any_hit", |b| {
        b.iter(|| {
            let mut hits = 0u32;
            for ray in &rays {
                hits += accel.any_hit(black_box(ray), 1e-4, f32::INFINITY, |_| true) as u32;
            }
            hits
        })
    });
    group.finish();
}

fn bvh_benches(c: &mut Criterion) {
    bench_scene(
        c,
        "triangles_10k",
        triangle_soup(),
        Vec3::new(0.5, -4.0, 1.0),
    );
    bench_scene(
        c,
        "spheres_on_ground",
        spheres_on_ground(),
        Vec3::new(0.0, -5.0, 2.0),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = bvh_benches
}
criterion_main!(benches);
