//! Every `unsafe` block of the crate lives under this module (the crate root denies
//! `unsafe_code` everywhere else): the SIMD paths with their run-time dispatch ([`simd`]),
//! and the spinning thread team, which hands a lifetime-erased job to its threads ([`team`]);
//! with the `mpi` feature, the communicator handed to the thread that runs the steps
//! (`serialized`).

#[cfg(feature = "mpi")]
pub(crate) mod serialized;
pub(crate) mod simd;
pub(crate) mod team;
