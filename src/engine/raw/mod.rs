//! Every `unsafe` block of the crate lives under this module (the crate root denies
//! `unsafe_code` everywhere else): the SIMD paths with their run-time dispatch ([`simd`]),
//! and the spinning thread team, which hands a lifetime-erased job to its threads ([`team`]).

pub(crate) mod simd;
pub(crate) mod team;
