//! A team of threads for one sheet: the caller and `n − 1` workers that
//! stay awake between the phases of a step.
//!
//! A step of the paper's sheet takes tens of microseconds, and each of its
//! phases a few: waking a sleeping pool (a condition variable, as rayon
//! does) costs about as much. So the workers spin on a generation counter
//! for a while after each phase (`SPIN`) and only then park; the caller
//! runs its own share as member 0 and spins until the others are done. One
//! phase costs two cache-line handoffs when the team is warm.
//!
//! [`Team::run`] runs `f(0)` … `f(n − 1)` once each, concurrently, and
//! returns when all have returned. A panic in any member is raised again in
//! the caller once every member has finished, so no member is left waiting.

use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a worker spins for the next phase before it parks.
const SPIN: Duration = Duration::from_micros(300);

/// The phase being run: a type-erased `&dyn Fn(usize) + Sync` (its
/// lifetime is the call to [`Team::run`], which outlives every use).
type Job<'a> = dyn Fn(usize) + Sync + 'a;

struct Shared {
    /// Bumped once per phase.
    generation: AtomicU64,
    /// The current phase (a `*const &Job`, null between phases).
    job: AtomicPtr<&'static Job<'static>>,
    /// Workers still running the current phase.
    remaining: AtomicUsize,
    /// A member's phase panicked.
    panicked: AtomicBool,
    /// The team is being dropped.
    shutdown: AtomicBool,
    /// Parked workers wait here.
    lock: Mutex<()>,
    wake: Condvar,
}

/// The caller plus `threads − 1` worker threads.
pub(crate) struct Team {
    threads: usize,
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
}

impl std::fmt::Debug for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Team({} threads)", self.threads)
    }
}

impl Team {
    /// A team of `threads` (at least 1) members. Errors if the system
    /// cannot start a thread (the threads started are stopped again).
    ///
    /// # Errors
    /// the system's error if a thread cannot be started.
    pub fn new(threads: usize) -> std::io::Result<Self> {
        let shared = Arc::new(Shared {
            generation: AtomicU64::new(0),
            job: AtomicPtr::new(std::ptr::null_mut()),
            remaining: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            shutdown: AtomicBool::new(false),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let mut team = Self {
            threads: threads.max(1),
            shared,
            workers: Vec::new(),
        };
        for member in 1..team.threads {
            let shared = team.shared.clone();
            let handle = std::thread::Builder::new()
                .name(format!("maille-sheet-{member}"))
                .spawn(move || worker(&shared, member))?;
            team.workers.push(handle);
        }
        Ok(team)
    }

    /// Members, the caller included.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Runs `f(m)` for every member `m` in `0..threads` at once, `f(0)` on
    /// the calling thread, and returns when every call has returned.
    /// Panics (after all have finished) if any call panicked.
    pub fn run<F: Fn(usize) + Sync>(&self, f: F) {
        if self.threads == 1 {
            f(0);
            return;
        }
        let job: &Job<'_> = &f;
        // SAFETY: the pointer is read by the workers only between the
        // generation bump below and their decrement of `remaining`, and this
        // call does not return (nor unwind) before `remaining` is zero, so
        // `f` outlives every use. The lifetime is erased only to store it.
        let job: &'static Job<'static> =
            unsafe { std::mem::transmute::<&Job<'_>, &'static Job<'static>>(job) };
        let slot: *const &'static Job<'static> = &job;
        let s = &*self.shared;
        s.remaining.store(self.threads - 1, Ordering::Relaxed);
        s.job.store(slot.cast_mut(), Ordering::Relaxed);
        s.generation.fetch_add(1, Ordering::SeqCst);
        {
            let _guard = s.lock.lock().unwrap_or_else(|p| p.into_inner());
            s.wake.notify_all();
        }
        let mine = catch_unwind(AssertUnwindSafe(|| f(0)));
        let mut spins = 0u32;
        while s.remaining.load(Ordering::Acquire) != 0 {
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(1024) {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        s.job.store(std::ptr::null_mut(), Ordering::Relaxed);
        if let Err(payload) = mine {
            resume_unwind(payload);
        }
        if s.panicked.swap(false, Ordering::Relaxed) {
            panic!("a sheet thread panicked");
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        let s = &*self.shared;
        s.shutdown.store(true, Ordering::SeqCst);
        s.generation.fetch_add(1, Ordering::SeqCst);
        {
            let _guard = s.lock.lock().unwrap_or_else(|p| p.into_inner());
            s.wake.notify_all();
        }
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

/// A worker's life: wait for a phase, run its share, report, repeat.
fn worker(s: &Shared, member: usize) {
    let mut seen = 0;
    loop {
        seen = wait_for_phase(s, seen);
        if s.shutdown.load(Ordering::Acquire) {
            return;
        }
        let slot = s.job.load(Ordering::Relaxed);
        // SAFETY: a phase's job is set before its generation is published
        // (SeqCst) and stays valid until `remaining` reaches zero, which
        // this worker's decrement below is part of.
        let job: &Job<'_> = unsafe { *slot };
        if catch_unwind(AssertUnwindSafe(|| job(member))).is_err() {
            s.panicked.store(true, Ordering::Relaxed);
        }
        s.remaining.fetch_sub(1, Ordering::Release);
    }
}

/// Waits until the generation moves past `seen` (spinning for [`SPIN`],
/// then parked), and returns the new generation.
fn wait_for_phase(s: &Shared, seen: u64) -> u64 {
    let start = Instant::now();
    let mut spins = 0u32;
    loop {
        let g = s.generation.load(Ordering::SeqCst);
        if g != seen {
            return g;
        }
        spins = spins.wrapping_add(1);
        if !spins.is_multiple_of(64) {
            std::hint::spin_loop();
            continue;
        }
        if start.elapsed() < SPIN {
            continue;
        }
        let mut guard = s.lock.lock().unwrap_or_else(|p| p.into_inner());
        loop {
            let g = s.generation.load(Ordering::SeqCst);
            if g != seen {
                return g;
            }
            guard = s.wake.wait(guard).unwrap_or_else(|p| p.into_inner());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Team;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn every_member_runs_once_per_phase() {
        let team = Team::new(3).unwrap();
        let count = AtomicUsize::new(0);
        let seen = [
            AtomicUsize::new(0),
            AtomicUsize::new(0),
            AtomicUsize::new(0),
        ];
        for _ in 0..1000 {
            team.run(|m| {
                count.fetch_add(1, Ordering::Relaxed);
                seen[m].fetch_add(1, Ordering::Relaxed);
            });
        }
        assert_eq!(count.load(Ordering::Relaxed), 3000);
        for s in &seen {
            assert_eq!(s.load(Ordering::Relaxed), 1000);
        }
        // After the workers have parked, a phase still reaches them.
        std::thread::sleep(std::time::Duration::from_millis(5));
        team.run(|m| {
            seen[m].fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(seen[2].load(Ordering::Relaxed), 1001);
    }

    #[test]
    fn a_panicking_member_is_raised_in_the_caller_and_the_team_goes_on() {
        let team = Team::new(2).unwrap();
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            team.run(|m| assert!(m != 1, "member 1 fails"))
        }));
        assert!(r.is_err());
        let count = AtomicUsize::new(0);
        team.run(|_| {
            count.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(count.load(Ordering::Relaxed), 2);
    }
}
