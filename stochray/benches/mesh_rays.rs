//! Ray queries alone (no shading) on meshes of a million triangles, one
//! thread: closest hit and any hit, for primary rays and incoherent rays.
//!
//! `cargo bench -p stochray --bench mesh_rays -- [--triangles N] [--runs R]
//! [--write FOLDER] [--build-only]`. Prints rays per CPU-second (the thread's CPU time, so a
//! shared machine disturbs it less than wall time), the median of R runs, and
//! the BVH build time (on a pool of one thread and of two: CPU seconds of the
//! process, and wall seconds) and size. `--write FOLDER` also writes the triangles,
//! the rays and our figures there for `scripts/embree_compare.py`, which runs
//! Embree on the very same data. `--only SCENE-SET` (repeatable, e.g.
//! `--only sphere-inside`) times just those ray sets, without the builds: for
//! `perf`.
//!
//! Scenes: `terrain`, the wavy surface of `scripts/mesh.py` (the same grid and
//! formula), seen by a 512 × 512 pinhole camera (`primary`) and hit by rays
//! leaving random points of it in random directions over it (`incoherent`);
//! `sphere`, a closed cube-sphere with rays from random points inside it in
//! random directions (`inside`: every ray hits, far from where it starts).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use stochray::accel::{Hierarchy, Leaves};
use stochray::geometry::{Mesh, MeshData};
use stochray::math::{Aabb, Ray, Vec3};
use stochray::sampling::rng::SplitMix64;

/// The library's SplitMix64: the same rays on every run.
struct Rng(SplitMix64);

impl Rng {
    fn uniform(&mut self) -> f32 {
        (self.0.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A direction uniform on the unit sphere.
    fn direction(&mut self) -> Vec3 {
        let z = 1.0 - 2.0 * self.uniform();
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = std::f32::consts::TAU * self.uniform();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// The surface of `scripts/mesh.py N`: a grid of `cells²` squares over
/// [-1, 1]², two triangles each, at height 0.1 sin 6x cos 6y.
fn terrain(target: usize) -> MeshData {
    let cells = ((target as f64 / 2.0).sqrt() as usize).max(1);
    let mut data = MeshData::default();
    for i in 0..=cells {
        for j in 0..=cells {
            let (x, y) = (
                2.0 * i as f64 / cells as f64 - 1.0,
                2.0 * j as f64 / cells as f64 - 1.0,
            );
            let z = 0.1 * (6.0 * x).sin() * (6.0 * y).cos();
            data.positions.push([x as f32, y as f32, z as f32]);
        }
    }
    let index = |i: usize, j: usize| (i * (cells + 1) + j) as u32;
    for i in 0..cells {
        for j in 0..cells {
            let (a, b, c, d) = (
                index(i, j),
                index(i + 1, j),
                index(i + 1, j + 1),
                index(i, j + 1),
            );
            data.triangles.push([a, b, c]);
            data.triangles.push([a, c, d]);
        }
    }
    data
}

/// A unit sphere made of the six faces of a cube, each a k × k grid pushed
/// out to the sphere: 12 k² triangles.
fn cube_sphere(target: usize) -> MeshData {
    let k = ((target as f64 / 12.0).sqrt() as usize).max(1);
    let mut data = MeshData::default();
    for face in 0..6 {
        let (axis, sign) = (face / 2, if face % 2 == 0 { 1.0 } else { -1.0 });
        let first = data.positions.len() as u32;
        for i in 0..=k {
            for j in 0..=k {
                let (u, v) = (
                    2.0 * i as f64 / k as f64 - 1.0,
                    2.0 * j as f64 / k as f64 - 1.0,
                );
                let mut p = [0.0f64; 3];
                p[axis] = sign;
                p[(axis + 1) % 3] = u * sign;
                p[(axis + 2) % 3] = v;
                let length = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                data.positions.push(p.map(|c| (c / length) as f32));
            }
        }
        let index = |i: usize, j: usize| first + (i * (k + 1) + j) as u32;
        for i in 0..k {
            for j in 0..k {
                let (a, b, c, d) = (
                    index(i, j),
                    index(i + 1, j),
                    index(i + 1, j + 1),
                    index(i, j + 1),
                );
                data.triangles.push([a, b, c]);
                data.triangles.push([a, c, d]);
            }
        }
    }
    data
}

fn vec3(p: [f32; 3]) -> Vec3 {
    Vec3::new(p[0], p[1], p[2])
}

/// `scripts/mesh.py`'s camera: eye (0, -2.2, 1.6) looking at the origin, z up,
/// 40° field of view, one ray through each pixel centre.
fn primary_rays(size: usize) -> Vec<Ray> {
    let eye = Vec3::new(0.0, -2.2, 1.6);
    let forward = (-eye).normalize();
    let right = forward.cross(Vec3::Z).normalize();
    let up = right.cross(forward);
    let half = (20.0f32).to_radians().tan();
    let mut rays = Vec::with_capacity(size * size);
    for row in 0..size {
        for column in 0..size {
            let x = ((column as f32 + 0.5) / size as f32 * 2.0 - 1.0) * half;
            let y = (1.0 - (row as f32 + 0.5) / size as f32 * 2.0) * half;
            rays.push(Ray::new(eye, (forward + right * x + up * y).normalize()));
        }
    }
    rays
}

/// Rays leaving random points of random triangles (a little above them) in
/// directions uniform over the side the triangle faces (+z for the terrain).
fn surface_rays(data: &MeshData, count: usize, rng: &mut Rng) -> Vec<Ray> {
    let mut rays = Vec::with_capacity(count);
    while rays.len() < count {
        let k = ((rng.uniform() as f64 * data.triangles.len() as f64) as usize)
            .min(data.triangles.len() - 1);
        let [a, b, c] = data.triangles[k].map(|i| vec3(data.positions[i as usize]));
        let (mut u, mut v) = (rng.uniform(), rng.uniform());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let mut normal = (b - a).cross(c - a).normalize();
        if normal.z < 0.0 {
            normal = -normal;
        }
        let point = a + (b - a) * u + (c - a) * v + normal * 1e-4;
        let mut dir = rng.direction();
        if dir.dot(normal) < 0.0 {
            dir = -dir;
        }
        rays.push(Ray::new(point, dir));
    }
    rays
}

/// Rays from points uniform in the ball of radius 0.9, directions uniform.
fn inside_rays(count: usize, rng: &mut Rng) -> Vec<Ray> {
    let mut rays = Vec::with_capacity(count);
    while rays.len() < count {
        let p = Vec3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 2.0 - Vec3::splat(1.0);
        if p.dot(p) <= 1.0 {
            rays.push(Ray::new(p * 0.9, rng.direction()));
        }
    }
    rays
}

/// The CPU time this thread (or with `CLOCK_PROCESS_CPUTIME_ID`, the whole
/// process) has used, in seconds.
#[cfg(unix)]
fn cpu_seconds(clock: libc::clockid_t) -> f64 {
    let mut time = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes the timespec it is given and nothing else.
    unsafe { libc::clock_gettime(clock, &mut time) };
    time.tv_sec as f64 + time.tv_nsec as f64 * 1e-9
}

#[cfg(unix)]
const THREAD: libc::clockid_t = libc::CLOCK_THREAD_CPUTIME_ID;
#[cfg(unix)]
const PROCESS: libc::clockid_t = libc::CLOCK_PROCESS_CPUTIME_ID;

#[cfg(not(unix))]
fn cpu_seconds(_: i32) -> f64 {
    0.0
}

#[cfg(not(unix))]
const THREAD: i32 = 0;
#[cfg(not(unix))]
const PROCESS: i32 = 0;

/// CPU seconds of `clock` (wall seconds where the CPU clock is missing) and
/// wall seconds of `work`.
fn timed_on<T>(clock: Clock, work: impl FnOnce() -> T) -> (T, f64, f64) {
    let (cpu, wall) = (cpu_seconds(clock), Instant::now());
    let result = work();
    let wall = wall.elapsed().as_secs_f64();
    let cpu = cpu_seconds(clock) - cpu;
    (result, if cpu > 0.0 { cpu } else { wall }, wall)
}

#[cfg(unix)]
type Clock = libc::clockid_t;
#[cfg(not(unix))]
type Clock = i32;

/// [`timed_on`] this thread's clock.
fn timed<T>(work: impl FnOnce() -> T) -> (T, f64, f64) {
    timed_on(THREAD, work)
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// What one query over one ray set found: hits and the sum of hit distances
/// (the same on every run, and comparable with Embree's).
#[derive(Clone, Copy, PartialEq)]
struct Tally {
    hits: u64,
    t_sum: f64,
}

fn closest_pass(mesh: &Mesh, rays: &[Ray]) -> Tally {
    let mut tally = Tally {
        hits: 0,
        t_sum: 0.0,
    };
    for ray in rays {
        if let Some(hit) = mesh.intersect(std::hint::black_box(ray), 0.0, f32::INFINITY) {
            tally.hits += 1;
            tally.t_sum += hit.t as f64;
        }
    }
    tally
}

fn any_pass(mesh: &Mesh, rays: &[Ray]) -> Tally {
    let mut tally = Tally {
        hits: 0,
        t_sum: 0.0,
    };
    for ray in rays {
        tally.hits += mesh.occludes(std::hint::black_box(ray), 0.0, f32::INFINITY) as u64;
    }
    tally
}

struct Options {
    triangles: usize,
    runs: usize,
    write: Option<PathBuf>,
    /// Only the builds (`--build-only`): for profiling them.
    build_only: bool,
    /// Only these ray sets (`sphere-inside`, ...), no build timings: for
    /// profiling one set.
    only: Vec<String>,
}

fn options() -> Options {
    let mut options = Options {
        triangles: 1_000_000,
        runs: 5,
        write: None,
        build_only: false,
        only: Vec::new(),
    };
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().expect("a value after the option");
        match arg.as_str() {
            "--triangles" => options.triangles = value().parse().expect("a count"),
            "--runs" => options.runs = value().parse().expect("a count"),
            "--write" => options.write = Some(PathBuf::from(value())),
            "--build-only" => options.build_only = true,
            "--only" => options.only.push(value()),
            // `cargo bench` passes `--bench`; other harness options are ignored.
            _ => {}
        }
    }
    options
}

fn write_f32s(out: &mut impl Write, values: impl Iterator<Item = f32>) -> std::io::Result<()> {
    for v in values {
        out.write_all(&v.to_le_bytes())?;
    }
    Ok(())
}

/// `NAME.mesh`: u32 vertex count, u32 triangle count, the vertices (3 f32
/// each), the triangles (3 u32 each); little-endian.
fn write_mesh(folder: &Path, name: &str, data: &MeshData) -> std::io::Result<()> {
    let mut out = BufWriter::new(File::create(folder.join(format!("{name}.mesh")))?);
    out.write_all(&(data.positions.len() as u32).to_le_bytes())?;
    out.write_all(&(data.triangles.len() as u32).to_le_bytes())?;
    write_f32s(&mut out, data.positions.iter().flatten().copied())?;
    for i in data.triangles.iter().flatten() {
        out.write_all(&i.to_le_bytes())?;
    }
    out.flush()
}

/// `NAME-SET.rays`: u32 ray count, the origins (3 f32 each), the directions.
fn write_rays(folder: &Path, name: &str, rays: &[Ray]) -> std::io::Result<()> {
    let mut out = BufWriter::new(File::create(folder.join(format!("{name}.rays")))?);
    out.write_all(&(rays.len() as u32).to_le_bytes())?;
    write_f32s(
        &mut out,
        rays.iter()
            .flat_map(|r| [r.origin.x, r.origin.y, r.origin.z]),
    )?;
    write_f32s(
        &mut out,
        rays.iter().flat_map(|r| [r.dir.x, r.dir.y, r.dir.z]),
    )?;
    out.flush()
}

fn main() -> std::io::Result<()> {
    let options = options();
    if let Some(folder) = &options.write {
        std::fs::create_dir_all(folder)?;
    }
    let mut report = String::new();
    let mut rng = Rng(SplitMix64::new(14));
    let scenes = [
        ("terrain", terrain(options.triangles)),
        ("sphere", cube_sphere(options.triangles)),
    ];
    println!(
        "one thread, {} runs each, median; CPU seconds",
        options.runs
    );
    for (name, data) in scenes {
        let triangles = data.triangles.len();
        let bounds_of = |t: [u32; 3]| {
            let [a, b, c] = t.map(|i| vec3(data.positions[i as usize]));
            Aabb::new(a, b).grow(c)
        };
        let mut bytes = 0.0;
        let mut sah = 0.0;
        let mut build = 0.0;
        let wanted = |set: &str| {
            options.only.is_empty() || options.only.iter().any(|o| *o == format!("{name}-{set}"))
        };
        let timed_builds: &[usize] = if options.only.is_empty() {
            &[1, 2]
        } else {
            &[]
        };
        for &threads in timed_builds {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a thread pool");
            let builds: Vec<(f64, f64)> = (0..options.runs.min(3))
                .map(|_| {
                    let ((tree, _), cpu, wall) = timed_on(PROCESS, || {
                        pool.install(|| {
                            Hierarchy::build(triangles, Leaves::Packets, |k| {
                                bounds_of(data.triangles[k])
                            })
                        })
                    });
                    bytes = tree.memory() as f64 / triangles as f64;
                    sah = tree.sah_cost();
                    (cpu, wall)
                })
                .collect();
            let cpu = median(builds.iter().map(|b| b.0).collect());
            let wall = median(builds.iter().map(|b| b.1).collect());
            if threads == 1 {
                build = cpu;
            }
            println!(
                "{name}: {triangles} triangles; BVH build on {threads} thread(s) {cpu:.3} CPU-s, {wall:.3} s wall ({:.3} CPU-s, {:.3} s wall per million)",
                cpu * 1e6 / triangles as f64,
                wall * 1e6 / triangles as f64
            );
        }
        if !timed_builds.is_empty() {
            println!("{name}: BVH nodes {bytes:.1} B a triangle, SAH cost {sah:.3}");
        }
        report += &format!("build {name} {triangles} {build:.4} {bytes:.2}\n");
        if options.build_only {
            continue;
        }
        let ray_sets = if name == "terrain" {
            vec![
                ("primary", primary_rays(512)),
                ("incoherent", surface_rays(&data, 512 * 512, &mut rng)),
            ]
        } else {
            vec![("inside", inside_rays(512 * 512, &mut rng))]
        };
        if let Some(folder) = &options.write {
            write_mesh(folder, name, &data)?;
            for (set, rays) in &ray_sets {
                write_rays(folder, &format!("{name}-{set}"), rays)?;
            }
        }
        let (mesh, _) = Mesh::new(data).expect("valid triangles");
        let mesh = mesh.expect("some triangles");
        println!(
            "{name}: the mesh holds {:.1} B a triangle (vertices, indices, BVH)",
            mesh.memory() as f64 / triangles as f64
        );
        for (set, rays) in ray_sets.iter().filter(|(set, _)| wanted(set)) {
            type Pass = fn(&Mesh, &[Ray]) -> Tally;
            for (query, pass) in [("closest", closest_pass as Pass), ("any", any_pass)] {
                let mut tally = None;
                let mut rates = Vec::new();
                for _ in 0..options.runs {
                    let (found, cpu, _) = timed(|| pass(&mesh, rays));
                    assert!(tally.is_none_or(|t| t == found), "runs disagree");
                    tally = Some(found);
                    rates.push(rays.len() as f64 / cpu);
                }
                let rate = median(rates);
                let tally = tally.expect("at least one run");
                println!(
                    "  {set:>10} {query:>7}: {:7.3} M rays/CPU-s  ({} of {} hit, mean t {:.6})",
                    rate * 1e-6,
                    tally.hits,
                    rays.len(),
                    tally.t_sum / tally.hits.max(1) as f64
                );
                report += &format!(
                    "rays {name}-{set} {query} {rate:.0} {} {:.9}\n",
                    tally.hits, tally.t_sum
                );
            }
        }
    }
    if let Some(folder) = &options.write {
        std::fs::write(folder.join("stochray.txt"), report)?;
    }
    Ok(())
}
