//! Every way bad input is refused, one test target with a module per contract (they were six
//! targets named by the issue or the date that brought them):
//!
//! - [`settings_named_with_their_range`]: a table of bad builder settings, each refused with
//!   a typed error naming the value and its allowed range;
//! - [`builder_refuses_what_would_fail_later`]: failures that used to surface late (absurd
//!   density, overlapping particles, negative durations, a dropped wall law) refused where
//!   they are given;
//! - [`restore_checks_every_value`]: a restore checks every value it reads, naming the
//!   particle and the field; what a restore may change;
//! - [`public_api_bad_input`]: each panic, abort, silent wrong result or misleading error an
//!   audit of the public API found, now a clear error;
//! - [`no_overflow_or_abort`]: inputs that once overflowed a counter or aborted the process;
//! - [`parsers_never_panic`]: bounded, deterministic fuzzing of the parsers of user data
//!   (scene TOML, LAMMPS / LIGGGHTS data files, checkpoints).

mod builder_refuses_what_would_fail_later;
#[path = "../common/framing.rs"]
mod framing;
mod no_overflow_or_abort;
mod parsers_never_panic;
mod public_api_bad_input;
mod restore_checks_every_value;
mod settings_named_with_their_range;
