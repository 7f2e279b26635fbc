//! Counts the heap allocations of each step of the paper's edge case at
//! 600 m/s (one sheet thread): `cargo run --release --example alloc_count`.
//! Set `MAILLE_ALLOC_TRACE=STEP` to print where step `STEP` allocates.
use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting the allocations of this thread.
struct Counting;

thread_local! {
    static COUNT: Cell<u64> = const { Cell::new(0) };
    static TRACE: Cell<bool> = const { Cell::new(false) };
    static TRACING: Cell<bool> = const { Cell::new(false) };
}

fn counted(size: usize) {
    COUNT.with(|n| n.set(n.get() + 1));
    if TRACE.with(Cell::get) && !TRACING.with(Cell::get) {
        TRACING.with(|t| t.set(true));
        let trace = std::backtrace::Backtrace::force_capture().to_string();
        let ours: Vec<&str> = trace
            .lines()
            .filter(|l| l.contains("maille") || l.contains("rapier"))
            .take(4)
            .collect();
        eprintln!("{size} bytes:\n{}", ours.join("\n"));
        TRACING.with(|t| t.set(false));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        counted(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        counted(size);
        unsafe { System.realloc(ptr, layout, size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn main() -> maille::Result<()> {
    let trace_step: Option<u64> = std::env::var("MAILLE_ALLOC_TRACE")
        .ok()
        .and_then(|s| s.parse().ok());
    let scenario = Scenario::paper(SupportCase::Edges, 600.0);
    let before = COUNT.with(Cell::get);
    let mut sim = Simulation::new(&scenario)?;
    let setup = COUNT.with(Cell::get) - before;
    let (mut steps, mut per_step) = (0u64, Vec::new());
    while sim.outcome().is_none() {
        TRACE.with(|t| t.set(trace_step == Some(steps + 1)));
        let start = COUNT.with(Cell::get);
        sim.step()?;
        TRACE.with(|t| t.set(false));
        per_step.push(COUNT.with(Cell::get) - start);
        steps += 1;
    }
    let later = &per_step[per_step.len().min(10)..];
    let mut sorted = later.to_vec();
    sorted.sort_unstable();
    println!(
        "setup {setup} allocations; {steps} steps: first {} allocations, from step 11 on \
         median {} and at most {} a step ({} in all)",
        per_step.first().copied().unwrap_or(0),
        sorted.get(sorted.len() / 2).copied().unwrap_or(0),
        sorted.last().copied().unwrap_or(0),
        later.iter().sum::<u64>()
    );
    Ok(())
}
