//! The per-point hot path allocates nothing once an evaluator is warm
//! (counted per thread with a global allocator wrapper, so the test
//! harness's own threads do not count).

use regenopt::bench::cases;
use regenopt::response::Evaluator;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn warm_evaluator_does_not_allocate() {
    for case in cases() {
        let mut ev = Evaluator::with_options(case.options);
        let mut d = case.design;
        assert!(
            d.evaluate_with(&mut ev).outputs().is_some(),
            "{}",
            case.name
        );
        let before = allocations();
        for i in 0..1000 {
            d.actuator.load_resistance = 5.0 + i as f64 * 0.2;
            d.actuator.skyhook_gain = (i % 7) as f64 * 300.0;
            assert!(d.evaluate_with(&mut ev).outputs().is_some());
        }
        let after = allocations();
        assert_eq!(
            after - before,
            0,
            "{}: {} allocations in 1000 points",
            case.name,
            after - before
        );
        // The counter does see allocations: the general route makes many.
        let before = allocations();
        assert!(d.evaluate_reference().outputs().is_some());
        assert!(allocations() > before);
    }
}
