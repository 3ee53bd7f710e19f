//! The process's allocator: the system's, except that an allocation that
//! fails ends the process with one line and exit code 2 (as the memory
//! guard's refusals), not Rust's abort with a backtrace. The guard
//! (`--max-memory`) refuses what it can foresee before any work; this is for
//! what it cannot, such as a scene whose text alone expands to more objects
//! than memory holds (a large file included a thousand times).

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write;

pub struct ReportingAllocator;

// SAFETY: every call is passed to `System` unchanged; only a null result
// (which the caller would treat as fatal anyway) is acted on.
unsafe impl GlobalAlloc for ReportingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract is `System`'s.
        let pointer = unsafe { System.alloc(layout) };
        if pointer.is_null() {
            out_of_memory(layout.size());
        }
        pointer
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as `alloc`.
        let pointer = unsafe { System.alloc_zeroed(layout) };
        if pointer.is_null() {
            out_of_memory(layout.size());
        }
        pointer
    }

    unsafe fn dealloc(&self, pointer: *mut u8, layout: Layout) {
        // SAFETY: as `alloc`.
        unsafe { System.dealloc(pointer, layout) }
    }

    unsafe fn realloc(&self, pointer: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as `alloc`.
        let moved = unsafe { System.realloc(pointer, layout, new_size) };
        if moved.is_null() {
            out_of_memory(new_size);
        }
        moved
    }
}

/// Says so and exits, allocating nothing: the message is formatted on the stack.
fn out_of_memory(bytes: usize) -> ! {
    let mut line = [0u8; 256];
    let room = {
        let mut rest = &mut line[..];
        let _ = writeln!(
            rest,
            "stochray: out of memory (an allocation of {} MiB failed): the scene needs \
             more memory than this machine, or its address-space limit, allows",
            bytes.div_ceil(1 << 20)
        );
        rest.len()
    };
    let _ = std::io::stderr().write_all(&line[..line.len() - room]);
    std::process::exit(2)
}
