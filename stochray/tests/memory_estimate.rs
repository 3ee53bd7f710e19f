//! The memory guard's estimate against what scenes really allocate: for
//! scenes of many objects of each kind, the bytes the parse and the build
//! hold at their peak are counted by a counting allocator, and the guard,
//! given exactly that as the limit, must refuse the render (its estimate is
//! at least what the scene takes). One test in this file: the counts are the
//! process's. (Measured at 20 000 of each: 729-988 bytes a primitive, 1 948 a
//! list of one sphere, 4 117 a textured sphere, 150 a triangle of a run.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use stochray::job::{parse, JobHooks, Mode, RenderOptions, SceneSource};
use stochray::lang::ParseOptions;

/// The system allocator, counting the bytes in use and their peak.
struct Counting;

static IN_USE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(bytes: usize) {
    let now = IN_USE.fetch_add(bytes, Ordering::Relaxed) + bytes;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is passed on to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) };
        IN_USE.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, p: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        let q = unsafe { System.realloc(p, layout, size) };
        if !q.is_null() {
            IN_USE.fetch_sub(layout.size(), Ordering::Relaxed);
            grew(size);
        }
        q
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

/// The scene line of the object numbered `i`.
type Line = fn(usize) -> String;

const VIEW: &str = "screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\n\
    surface s diffuse 0.8 0.2 0.2\n";

#[test]
fn the_memory_guard_counts_at_least_what_scenes_of_each_kind_take() {
    const N: usize = 20_000;
    let kinds: [(&str, Line); 9] = [
        ("spheres", |i| format!("sphere 0.01 {i} 0 0")),
        ("boxes", |i| format!("box {i} 0 0 {i}.5 1 1")),
        ("cylinders", |i| format!("cylinder 0.1 {i} 0 0 {i} 0 1")),
        ("cones", |i| format!("cone 1 {i} 0 0 0.5 {i} 0 1")),
        ("tori", |i| format!("torus 1 0.1 {i} 0 0 0 0 1")),
        ("polygons", |i| {
            format!("poly {i} 0 0 {i} 1 0 {i} 1 1 {i} 0 1")
        }),
        ("lists of one sphere", |i| {
            format!("list sphere 0.01 {i} 0 0 end")
        }),
        ("textured spheres", |i| {
            format!("sphere 0.01 {i} 0 0 texture checker s")
        }),
        ("triangles", |i| format!("triangle {i} 0 0 {i} 1 0 {i} 0 1")),
    ];
    for (kind, line) in kinds {
        let text: String = (0..N).map(|i| line(i) + "\n").collect();
        let source = SceneSource::Text {
            name: "many.ray".into(),
            text: format!("{VIEW}{text}"),
        };
        let options = RenderOptions {
            mode: Some(Mode::Uniform),
            threads: 1,
            ..RenderOptions::default()
        };
        let before = IN_USE.load(Ordering::Relaxed);
        PEAK.store(before, Ordering::Relaxed);
        let loaded = parse(&source, &ParseOptions::default()).unwrap();
        if let Err(e) = loaded.scene(&options) {
            panic!("{kind}: {e}");
        }
        let taken = PEAK.load(Ordering::Relaxed) - before;
        drop(loaded);
        let loaded = parse(&source, &ParseOptions::default()).unwrap();
        let limited = RenderOptions {
            max_memory: Some(taken as u64),
            ..options
        };
        let result = loaded.render(&limited, &JobHooks::default());
        assert!(
            result.is_err_and(|e| e.to_string().contains("--max-memory")),
            "{N} {kind} took {taken} bytes ({} a piece), which the guard allowed",
            taken / N
        );
    }
}
