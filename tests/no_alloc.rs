//! The time step allocates nothing: after a warm-up, steps of a footing in
//! large deformation (particles crossing cells, the active set rebuilt, EVS,
//! Tresca) and of a small-strain case make no heap allocation at all.

use mpm::case::Case;
use mpm::case::problem::setup;
use mpm::material::Tresca;
use mpm::solver::{DynamicRelaxation, Solver};
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // Count only the stepping thread's allocations: the test harness's own
    // threads may allocate at any time.
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

fn count() {
    if COUNTING.with(|c| c.get()) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded as is to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded as is to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: forwarded as is to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn footing(mode: &str) -> (Solver<Tresca, 4>, DynamicRelaxation) {
    // 100 to 400 particles: under one chunk, so the loops run inline
    let case =
        Case::default_case(&[format!("solver.mode={mode}"), "mesh.block.h=1.0".into()]).unwrap();
    setup(&case, Path::new("default")).unwrap().build()
}

#[test]
fn time_steps_allocate_nothing() {
    for mode in ["large", "small"] {
        let (mut s, mut dr) = footing(mode);
        // far past collapse, so that particles cross cells and the active
        // set is rebuilt during the counted steps; reorder on every change
        s.loads.pressure = 900e3;
        s.reorder.fraction = 0.0;
        for _ in 0..50 {
            dr.explicit.step(&mut s).unwrap();
        }
        let cells_before = s.particles.cell.clone();
        let ids_before = s.particles.id.clone();
        let reorders = s.reorder.count;
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        COUNTING.with(|c| c.set(true));
        for _ in 0..2000 {
            dr.explicit.step(&mut s).unwrap();
        }
        COUNTING.with(|c| c.set(false));
        let made = ALLOCATIONS.load(Ordering::Relaxed) - before;
        let p = &s.particles;
        let mut at = vec![0; p.len()];
        for (k, &i) in ids_before.iter().enumerate() {
            at[i as usize] = k;
        }
        let crossed = (0..p.len())
            .filter(|&k| cells_before[at[p.id[k] as usize]] != p.cell[k])
            .count();
        if mode == "large" {
            assert!(
                crossed > 0 && s.reorder.count > reorders,
                "no particle changed cell: the test would not cover the rebuild and the reorder"
            );
        }
        assert_eq!(made, 0, "{mode}: {made} allocations in 2000 time steps");
    }
}
