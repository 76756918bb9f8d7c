//! The `mpi` domain's communicator on the thread that runs the steps.
//!
//! `Simulation::run_steps` runs its loop inside the simulation's rayon pool, on one of the
//! pool's threads, while the calling thread waits; the domain's exchanges run between the
//! steps, inside that loop. An MPI communicator handle is not `Send` (it is a pointer into
//! the MPI library), so this wrapper asserts it: the domain refuses to start unless MPI was
//! initialised with at least `MPI_THREAD_SERIALIZED` (any thread may call MPI, one at a time),
//! and only the one thread running the loop touches the communicator while the loop runs,
//! the caller's thread only before and after it.

/// A value handed to the thread that runs the steps (see the module's documentation).
pub(crate) struct Serialized<T>(T);

impl<T> Serialized<T> {
    /// Wraps `value`; the caller promises the threading level described above.
    pub(crate) fn new(value: T) -> Self {
        Serialized(value)
    }
    /// The value.
    pub(crate) fn get(&self) -> &T {
        &self.0
    }
}

// SAFETY: MPI runs at MPI_THREAD_SERIALIZED or above (checked by the domain before it wraps
// a communicator), and the domain's calls are sequential: one thread at a time uses it.
unsafe impl<T> Send for Serialized<T> {}
