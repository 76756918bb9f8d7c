//! The block plan: contiguous particle blocks for the parallel force loop, balanced by
//! work, and the index of the pairs that cross from one block into a later one.
//!
//! The blocking never changes a result (each particle's sum keeps its order), only the
//! balance between threads.

use super::{Engine, PairResult};
use crate::contact::ContactLaw;
use crate::neighbour::NeighbourList;

impl<L: ContactLaw> Engine<L> {
    /// Splits the particles into contiguous blocks for the parallel force loop and indexes
    /// the pairs that cross from one block into a later one. Needs a built pair list (see
    /// [`Self::replan`]).
    pub(super) fn plan_blocks(&mut self, nl: &NeighbourList, n: usize) {
        self.lists_valid = false;
        let threads = rayon::current_num_threads();
        // A team runs one block per thread (balanced by weight below, fewest cross-block
        // pairs); rayon's work stealing gets four per thread to balance.
        let per_thread = if self.team.is_some() { 1 } else { 4 };
        let nb = if threads <= 1 { 1 } else { (per_thread * threads).min(n / 128).max(1) };
        // Equal work per block: a particle weighs as much as about two listed pairs. On the
        // team, each block's measured time per unit of weight since the last plan scales the
        // weight of the particles now in its index range (the block holding the cross-block
        // pairs is slower per weight). The blocking never changes a result, only the balance.
        let mut scale: Vec<(usize, f64)> = Vec::new();
        let (busy, weights) = (&self.block_busy, &self.block_weight);
        let total_busy: f64 = busy.iter().sum();
        if self.team.is_some() && busy.len() == nb && busy.len() == self.blocks.len() && total_busy > 0.0 {
            let total_weight: f64 = weights.iter().sum();
            for (b, &(_, hi)) in self.blocks.iter().enumerate() {
                let k = (busy[b] / total_busy) / (weights[b] / total_weight).max(f64::MIN_POSITIVE);
                scale.push((hi as usize, k.clamp(0.5, 2.0)));
            }
        }
        let pairs = |i: usize| 2 + nl.row_start(i + 1) - nl.row_start(i);
        let weight: Vec<f64> = {
            let mut at = 0;
            (0..n)
                .map(|i| {
                    while at + 1 < scale.len() && i >= scale[at].0 {
                        at += 1;
                    }
                    pairs(i) as f64 * scale.get(at).map_or(1.0, |s| s.1)
                })
                .collect()
        };
        let total: f64 = weight.iter().sum();
        self.blocks.clear();
        let mut lo = 0;
        let mut acc = 0.0;
        for (i, &wi) in weight.iter().enumerate() {
            if self.blocks.len() + 1 == nb {
                break;
            }
            acc += wi;
            if acc * nb as f64 >= total * (self.blocks.len() + 1) as f64 {
                self.blocks.push((lo as u32, (i + 1) as u32));
                lo = i + 1;
            }
        }
        self.blocks.push((lo as u32, n as u32));
        self.block_busy = vec![0.0; self.blocks.len()];
        self.block_weight =
            self.blocks.iter().map(|&(lo, hi)| (lo as usize..hi as usize).map(pairs).sum::<usize>() as f64).collect();
        let (first, second) = (nl.first(), nl.second());
        self.boundary.clear();
        self.boundary_start.clear();
        for &(lo, hi) in &self.blocks {
            self.boundary_start.push(self.boundary.len() as u32);
            for k in nl.row_start(lo as usize)..nl.row_start(hi as usize) {
                debug_assert!(first[k] >= lo && first[k] < hi);
                if second[k] >= hi {
                    self.boundary.push(k as u32);
                }
            }
        }
        self.boundary_start.push(self.boundary.len() as u32);
        self.boundary_results.resize(self.boundary.len(), PairResult::default());
        // Incoming boundary pairs per particle (second member), in ascending pair order.
        self.incoming_start.clear();
        self.incoming_start.resize(n + 1, 0);
        for &k in &self.boundary {
            self.incoming_start[second[k as usize] as usize + 1] += 1;
        }
        for j in 0..n {
            self.incoming_start[j + 1] += self.incoming_start[j];
        }
        self.incoming.clear();
        self.incoming.resize(self.boundary.len(), 0);
        let mut fill = self.incoming_start.clone();
        for (slot, &k) in self.boundary.iter().enumerate() {
            let j = second[k as usize] as usize;
            self.incoming[fill[j] as usize] = slot as u32;
            fill[j] += 1;
        }
    }
}
