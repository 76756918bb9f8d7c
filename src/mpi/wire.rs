//! Packing particles and histories into bytes, slab arithmetic, and the ranks' agreement
//! checks.

use mpi::collective::SystemOperation;
use mpi::traits::*;

use super::{SimpleCommunicator, distributed};
use crate::checkpoint::{Reader, Writer};
use crate::error::Result;
use crate::particles::Particles;

/// Writes `p` (count, then every column).
pub(super) fn pack_particles(w: &mut Writer, p: &Particles) {
    w.u64(p.len() as u64);
    p.save_columns(w);
}

/// Reads what [`pack_particles`] wrote.
pub(super) fn unpack_particles(r: &mut Reader<'_>, period: Option<f64>) -> Result<Particles> {
    let n = r.u64()? as usize;
    Particles::load_columns(r, n, period)
}

/// Splits layers holding `counts` particles into `parts` runs of at least one layer,
/// balanced by particle count: the runs' boundaries are the first layers at which the
/// running count reaches k/parts of the total.
pub(super) fn split(counts: &[u64], parts: usize) -> Vec<(usize, usize)> {
    let d = counts.len();
    let mut prefix = vec![0u128; d + 1];
    for (l, &c) in counts.iter().enumerate() {
        prefix[l + 1] = prefix[l] + c as u128;
    }
    let total = prefix[d];
    let mut bounds = vec![0usize; parts + 1];
    bounds[parts] = d;
    for k in 1..parts {
        let (lo, hi) = (bounds[k - 1] + 1, d - (parts - k));
        let target = k as u128 * total;
        bounds[k] = (lo..=hi).find(|&b| prefix[b] * parts as u128 >= target).unwrap_or(hi);
    }
    (0..parts).map(|k| (bounds[k], bounds[k + 1])).collect()
}

/// The rows `idx` of `src`, `k` items per row.
pub(super) fn rows<T: Copy>(src: &[T], idx: &[u32], k: usize) -> Vec<T> {
    let mut out = Vec::with_capacity(idx.len() * k);
    for &i in idx {
        out.extend_from_slice(&src[i as usize * k..(i as usize + 1) * k]);
    }
    out
}

/// Prefix sums of `counts` (MPI displacements).
pub(super) fn displacements(counts: &[i32]) -> Vec<i32> {
    let mut at = 0;
    counts
        .iter()
        .map(|&c| {
            let d = at;
            at += c;
            d
        })
        .collect()
}

/// Rank 0's `head` and `list` broadcast and compared on every rank; every rank returns the
/// same answer (an error when any rank's differ from rank 0's).
pub(super) fn agree(comm: &SimpleCommunicator, head: &[u64; 3], list: &[u64]) -> Result<()> {
    let root = comm.process_at_rank(0);
    let mut theirs = *head;
    root.broadcast_into(&mut theirs[..]);
    // Lists of rank 0's length (a rank with another length differs anyway).
    let mut their_list = vec![0u64; theirs[2] as usize];
    if comm.rank() == 0 {
        their_list.copy_from_slice(list);
    }
    root.broadcast_into(&mut their_list[..]);
    let differs = u8::from(theirs != *head || their_list != list);
    let mut any = 0u8;
    comm.all_reduce_into(&differs, &mut any, SystemOperation::max());
    if any == 1 {
        return Err(distributed(
            "the ranks were given different simulations (particle count or state hash) or different \
             observer intervals: every rank must pass the same simulation with the same observers",
        ));
    }
    Ok(())
}
