//! A team of spinning threads for the parallel regions of one time step.
//!
//! A step has two short parallel regions (cross-block pairs, then the blocks with their
//! integrator update), each a fraction of a millisecond. Between regions rayon lets idle
//! threads fall asleep after a few dozen yields, and on a virtual machine waking a sleeping
//! thread costs tens of microseconds, several per cent of a step. While
//! [`crate::Simulation::run_steps`] runs, the other threads of the simulation's pool stay in
//! [`Team::work`] instead: they spin on an epoch counter, run each region's job for their
//! index as soon as it is posted, and between regions keep executing rayon's pending work
//! (`rayon::yield_now`), so the rayon-parallel stages (the neighbour rebuild) still use
//! every thread. After 20 µs without a region they also give the core away on every round,
//! so that with more runnable threads than cores (several simulations at once) the thread
//! with work runs, and a long serial stretch (an observer writing a file) does not starve
//! other processes: they yield to the OS (`std::thread::yield_now`), and once a yield has
//! lost the core for more than 1 ms (another process ran) they sleep instead (parked, woken
//! as soon as a region is posted or a member finishes), because a woken thread takes its core
//! back at once from lower-priority work where a yielded one waits for the scheduler's tick
//! (`docs/performance.md`: 2–2.5× beside a niced background run, the same on idle cores).
//!
//! The assignment of jobs to threads does not affect results: each region's job writes
//! disjoint data and the reductions are combined in a fixed order by the caller.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A job for one region: called once with each member index `0..size`.
type Job<'a> = &'a (dyn Fn(usize) + Sync + 'a);

/// The shared state of one team.
#[derive(Debug, Default)]
struct Shared {
    /// Bumped when a region's job is posted.
    epoch: AtomicU64,
    /// Members (other than the driver) that finished the current region.
    done: AtomicUsize,
    /// The current job, lifetime erased; valid from the epoch bump until `done` reaches
    /// the member count, and only read in that window.
    job: Mutex<Option<JobPtr>>,
    stop: AtomicBool,
    /// The members' threads as they join, woken when a region is posted (they may be
    /// parked); frozen into `woken` once all have joined.
    joining: Mutex<Vec<std::thread::Thread>>,
    /// Every member's thread, set once all have joined (read without a lock per region).
    woken: std::sync::OnceLock<Box<[std::thread::Thread]>>,
    /// The driver's thread, woken when a member finishes (it may be parked).
    driver: std::sync::OnceLock<std::thread::Thread>,
    /// The first panic of a member in the current region, re-raised on the driver.
    panic: Mutex<Option<Box<dyn std::any::Any + Send>>>,
}

#[derive(Clone, Copy)]
struct JobPtr(*const (dyn Fn(usize) + Sync + 'static));

impl std::fmt::Debug for JobPtr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("JobPtr")
    }
}

// SAFETY: the pointee is `Sync` and only called while `Team::fork` keeps it alive.
unsafe impl Send for JobPtr {}

/// A handle to a running team, held by the driving thread.
#[derive(Debug)]
pub(crate) struct Team {
    shared: Arc<Shared>,
    size: usize,
    /// Pool index of the driving thread: only it may post regions.
    driver: usize,
}

impl Team {
    /// Whether a team pays on the current pool: more than one thread, and no more threads
    /// than the machine runs at once (spinning threads must not wait for a core).
    pub(crate) fn worthwhile() -> bool {
        let threads = rayon::current_num_threads();
        threads > 1 && std::thread::available_parallelism().is_ok_and(|c| threads <= c.get())
    }

    /// Starts a team on the current rayon pool: the calling thread (which must be one of
    /// the pool's threads) drives it, every other thread of the pool joins as a member.
    pub(crate) fn start() -> Team {
        let size = rayon::current_num_threads();
        let driver = rayon::current_thread_index().expect("Team::start inside the pool");
        let shared = Arc::new(Shared::default());
        shared.driver.set(std::thread::current()).expect("a new team");
        let s = Arc::clone(&shared);
        rayon::spawn_broadcast(move |ctx| {
            let i = ctx.index();
            if i != driver {
                // Members are numbered 1.. in pool order, skipping the driver.
                Team::work(&s, if i < driver { i + 1 } else { i });
            }
        });
        Team { shared, size, driver }
    }

    /// Runs `job(0)` on the driver and `job(m)` on member `m`, for every member, and
    /// returns when all have finished.
    pub(crate) fn fork(&self, job: Job<'_>) {
        // Regions from any other thread would mix up the epoch and `done` counts.
        assert_eq!(rayon::current_thread_index(), Some(self.driver), "a team's regions come from its driver");
        let s = &*self.shared;
        // SAFETY: the erased pointer is only dereferenced by members between the epoch
        // bump below and their `done` increment, and this function does not return (and so
        // `job` stays borrowed) until every member has incremented `done`.
        let erased: *const (dyn Fn(usize) + Sync + 'static) = unsafe { std::mem::transmute(job as *const _) };
        *s.job.lock().unwrap_or_else(|e| e.into_inner()) = Some(JobPtr(erased));
        s.done.store(0, Ordering::Relaxed);
        s.epoch.fetch_add(1, Ordering::Release);
        // A member that waited long may be parked: wake it (an unpark of a thread that is
        // not parked only leaves a token, so the next park returns at once).
        match s.woken.get() {
            Some(all) => all.iter().for_each(|t| t.unpark()),
            None => s.joining.lock().unwrap_or_else(|e| e.into_inner()).iter().for_each(|t| t.unpark()),
        }
        // Waits for the members even if `job(0)` unwinds, so none outlives the borrow.
        let wait = WaitForMembers { s, members: self.size - 1 };
        job(0);
        drop(wait);
        // A member's panic surfaces here, as it would from a rayon join.
        if let Some(payload) = s.panic.lock().unwrap_or_else(|e| e.into_inner()).take() {
            std::panic::resume_unwind(payload);
        }
    }

    /// Runs `f` on every item, item `b` on member `b % size`, and returns the results in
    /// item order.
    pub(crate) fn map<I: Send, R: Send>(&self, items: Vec<I>, f: impl Fn(I) -> R + Sync) -> Vec<R> {
        let slots: Vec<Mutex<(Option<I>, Option<R>)>> =
            items.into_iter().map(|i| Mutex::new((Some(i), None))).collect();
        self.fork(&|m| {
            for slot in slots.iter().skip(m).step_by(self.size) {
                let item = slot.lock().unwrap_or_else(|e| e.into_inner()).0.take();
                if let Some(item) = item {
                    let r = f(item);
                    slot.lock().unwrap_or_else(|e| e.into_inner()).1 = Some(r);
                }
            }
        });
        slots
            .into_iter()
            .map(|s| s.into_inner().unwrap_or_else(|e| e.into_inner()).1.expect("every item ran"))
            .collect()
    }

    /// A member's loop: wait for a region, run its job, repeat until stopped.
    fn work(s: &Shared, member: usize) {
        // Epoch 0 is the team's start: a member that joins late still sees the first region.
        let mut seen = 0;
        {
            let mut joining = s.joining.lock().unwrap_or_else(|e| e.into_inner());
            joining.push(std::thread::current());
            if joining.len() + 1 == rayon::current_num_threads() {
                let _ = s.woken.set(joining.clone().into_boxed_slice());
            }
        }
        loop {
            let mut wait = Backoff::new();
            loop {
                let e = s.epoch.load(Ordering::Acquire);
                if e != seen {
                    seen = e;
                    break;
                }
                if s.stop.load(Ordering::Relaxed) {
                    return;
                }
                wait.round();
            }
            let job = *s.job.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(JobPtr(p)) = job {
                // SAFETY: see `fork`: the job is alive until `done` is incremented.
                let run = std::panic::AssertUnwindSafe(|| unsafe { (*p)(member) });
                // A panic must neither abort the process (rayon's default for a panic in a
                // spawned job) nor leave `done` short: keep it for the driver.
                if let Err(payload) = std::panic::catch_unwind(run) {
                    s.panic.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(payload);
                }
            }
            s.done.fetch_add(1, Ordering::Release);
            if let Some(t) = s.driver.get() {
                t.unpark();
            }
        }
    }
}

/// How long a waiting thread spins before it starts giving its core away.
const SPIN: Duration = Duration::from_micros(20);
/// The longest a patient waiter sleeps before it looks for rayon work again.
const PARK: Duration = Duration::from_micros(50);

/// Waiting without sleeping: spin for [`SPIN`] (the gap between a step's regions is a few
/// microseconds), then on every round run a piece of pending rayon work or, if there is
/// none, yield the core to the OS (so that with more runnable threads than cores the thread
/// that has work gets to run).
struct Backoff {
    since: Instant,
    spins: u32,
    patient: bool,
}

impl Backoff {
    fn new() -> Backoff {
        Backoff { since: Instant::now(), spins: 0, patient: false }
    }

    #[inline]
    fn round(&mut self) {
        if !self.patient {
            self.spins = self.spins.wrapping_add(1);
            if !self.spins.is_multiple_of(64) {
                std::hint::spin_loop();
                return;
            }
            self.patient = self.since.elapsed() > SPIN;
        }
        // Help with rayon work (the rebuild) while waiting; with none, sleep until woken
        // (a region posted, a member done) or for at most `PARK`, to look for rayon work
        // again. Sleeping rather than yielding lets a woken thread take its core back at
        // once from lower-priority work, which a yield does not.
        if matches!(rayon::yield_now(), Some(rayon::Yield::Idle)) && self.patient {
            give_way();
        }
    }
}

thread_local! {
    /// Patient rounds this thread still sleeps instead of yielding (see [`give_way`]).
    static SLEEP_ROUNDS: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

/// A yield that took longer than this gave the core to another process.
const LOST_CORE: Duration = Duration::from_micros(1000);
/// Patient rounds spent sleeping after a yield lost the core, before yielding is tried again.
const SLEEP_FOR: u32 = 1000;

/// Gives the core away for a patient waiter. With nothing else to run on the core, a yield
/// returns at once and costs nothing, so the thread yields. When a yield loses the core to
/// another process for longer than [`LOST_CORE`], the thread sleeps instead (parked, woken
/// when a region is posted or a member finishes, or after [`PARK`] to look for rayon work)
/// for the next [`SLEEP_FOR`] patient rounds: a woken thread takes its core back at once
/// from lower-priority work, where a yielded one waits for the scheduler's next tick.
fn give_way() {
    SLEEP_ROUNDS.with(|left| {
        if left.get() > 0 {
            left.set(left.get() - 1);
            std::thread::park_timeout(PARK);
            return;
        }
        let t = Instant::now();
        std::thread::yield_now();
        if t.elapsed() > LOST_CORE {
            left.set(SLEEP_FOR);
        }
    });
}

/// Waits until every member has finished the current region, then withdraws the job.
struct WaitForMembers<'a> {
    s: &'a Shared,
    members: usize,
}

impl Drop for WaitForMembers<'_> {
    fn drop(&mut self) {
        let mut wait = Backoff::new();
        while self.s.done.load(Ordering::Acquire) < self.members {
            wait.round();
        }
        *self.s.job.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        // Members return at their next check; nothing of theirs borrows the caller.
        self.shared.stop.store(true, Ordering::Relaxed);
    }
}
