//! The integration tests that need no process of their own, as one test binary: the
//! crate's generic engine is compiled once for all of them instead of once per file (with
//! one binary per file, building the tests was most of CI's time on 2 cores). Run one
//! file's tests with `cargo test --release --test suite <file>::`, for example
//! `cargo test --release --test suite tangential::`.
//!
//! Apart, each its own binary: the portable pass's `golden`, `determinism` and
//! `contact_invariants`, the feature pass's `scenes` and `mpi`, and those that read or
//! change their process (`memory` reads its peak RSS; `panics`, `atomic_writes`,
//! `output_failure` and `examples_help` run child processes or catch panics); `refusals`
//! is already one binary of several files.

/// The flat floor that `clumps`, `mesh_walls` and `rolling` share.
#[path = "../common/floor.rs"]
mod common_floor;

mod checkpoint;
mod clumps;
mod cohesion;
mod collisions;
mod dispersion;
mod drum;
mod dump_measures;
mod floors;
mod force_chains;
mod hard_cases;
mod hertz;
mod law_parts;
mod law_seams;
mod lifters;
mod mesh_walls;
mod mixing;
mod nothing_silent;
mod poured;
mod readable_numbers;
mod rolling;
mod scene_dyn;
mod shipped_data;
mod species;
mod tangential;
mod vtk;
mod walls;
