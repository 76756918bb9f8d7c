//! A panic inside `run_steps` (in an observer, or in a user's contact law on any thread)
//! reaches the caller like any panic, never aborts the process, and leaves the simulation
//! usable: the threads that ran the step's parallel regions go back to the pool.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use drumdem::contact::Kinematics;
use drumdem::prelude::*;

/// Runs `f` on its own thread and fails the test if it has not finished within a minute
/// (a hang must fail, not stall CI).
fn within_a_minute(f: impl FnOnce() + Send + 'static) {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        f();
        tx.send(()).unwrap();
    });
    rx.recv_timeout(Duration::from_secs(60)).expect("did not finish within a minute (hang?)");
}

fn drum() -> Drum<Periodic> {
    Drum::periodic(0.03, 0.04, rpm(10.0))
}

#[test]
fn an_observer_panic_reaches_the_caller_and_the_simulation_goes_on() {
    within_a_minute(|| {
        let mut sim =
            SimulationBuilder::new().geometry(drum()).fill(Fill::lattice(400)).seed(2).threads(2).build().unwrap();
        let armed = std::sync::Arc::new(AtomicBool::new(true));
        let a = armed.clone();
        sim.attach(5, move |f: &Frame<'_>| {
            if f.step == 10 && a.load(Ordering::Relaxed) {
                panic!("observer failed at step 10");
            }
        })
        .unwrap();
        let r = catch_unwind(AssertUnwindSafe(|| sim.run_steps(100)));
        assert!(r.is_err(), "the observer's panic must reach the caller");
        assert_eq!(sim.steps(), 10);
        armed.store(false, Ordering::Relaxed);
        sim.step().unwrap();
        sim.run_steps(50).unwrap();
        assert_eq!(sim.steps(), 61);
    });
}

/// The Table 1 law, panicking while `armed` on the threads selected by `on_thread`.
#[derive(Debug, Clone)]
struct Fragile {
    law: LinearSpringDashpot,
    on_thread: Option<usize>,
}

static ARMED: AtomicBool = AtomicBool::new(false);

impl ContactLaw for Fragile {
    type History = Vec3;
    fn force(&self, k: &Kinematics, h: &mut Vec3, dt: f64) -> Vec3 {
        let here = rayon::current_thread_index();
        if ARMED.load(Ordering::Relaxed) && self.on_thread.is_none_or(|t| here == Some(t)) {
            panic!("contact law failed on thread {here:?}");
        }
        self.law.force(k, h, dt)
    }
    fn normal_force(&self, k: &Kinematics) -> f64 {
        self.law.normal_force(k)
    }
    fn collision_time(&self, c: &drumdem::contact::CollisionScale) -> f64 {
        self.law.collision_time(c)
    }
    fn validate(&self) -> drumdem::Result<()> {
        self.law.validate()
    }
}

#[test]
fn a_contact_law_panic_on_any_thread_reaches_the_caller() {
    within_a_minute(|| {
        // On every thread, then on each of the two pool threads alone (one of them is the
        // driver of the step's parallel regions, the other a member).
        for on_thread in [None, Some(0), Some(1)] {
            let law = Fragile { law: LinearSpringDashpot::table1(), on_thread };
            let mut sim = SimulationBuilder::new()
                .geometry(drum())
                .law(law)
                .fill(Fill::lattice(400))
                .seed(2)
                .threads(2)
                .build()
                .unwrap();
            sim.run_steps(200).unwrap();
            ARMED.store(true, Ordering::Relaxed);
            // A thread panics only once it evaluates a contact, and work stealing decides
            // which thread takes which chunk: a busy machine could leave one thread idle for
            // a while, so rounds of 100 steps go on (20 at most) until the panic comes.
            let mut panicked = false;
            for _ in 0..20 {
                if catch_unwind(AssertUnwindSafe(|| sim.run_steps(100))).is_err() {
                    panicked = true;
                    break;
                }
            }
            ARMED.store(false, Ordering::Relaxed);
            assert!(panicked, "the law's panic on {on_thread:?} must reach the caller");
            sim.run_steps(50).unwrap();
        }
    });
}
