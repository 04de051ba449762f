//! No allocation in the step loop once the buffers reached their high-water mark
//! (counted with a counting global allocator; serial path).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn steps_do_not_allocate_in_steady_state() {
    // The JKR bench pack, cut to its lowest 5 layers (3125 particles) so the test stays short.
    let (mut w, dt) =
        tilth_dem::bench::settle_world(tilth_dem::bench::BenchCase::SettleJkr, 1).unwrap();
    w.remove_particles(|i, p| p.pos[i].z > 5.0 * 2.1 * 0.004);
    assert_eq!(w.particles().len(), 3125);
    w.run(dt, 1000).unwrap();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let rebuilds = w.rebuilds();
    // Force a rebuild at every step (and so a spatial sort every 20th) to cover that path.
    for _ in 0..400 {
        w.request_rebuild();
        w.step(dt).unwrap();
    }
    let allocated = ALLOCATIONS.load(Ordering::Relaxed) - before;
    let rebuilt = w.rebuilds() - rebuilds;
    eprintln!("{allocated} allocations in 400 steps with {rebuilt} neighbour rebuilds");
    assert!(rebuilt >= 400, "the test must cover rebuilds");
    assert_eq!(allocated, 0);
}
