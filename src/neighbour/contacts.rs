//! The contact state: the pair list and everything aligned with it (one history per listed
//! pair), the wall histories of every particle, and the map from walls to history slots.
//!
//! One owner: the simulation holds it and lends it to the engine for a step; checkpoints,
//! restores and the MPI domain's migration go through its methods, never through the
//! engine, whose buffers are scratch that can be dropped and rebuilt at any time.

use super::NeighbourList;
use crate::checkpoint::{HistoryData, Reader, Writer};
use crate::error::{Error, Result};
use crate::geometry::{MAX_HISTORY_SLOTS, Wall, history_slots};
use crate::math::Vec3;

/// Most wall-history slots a geometry may need ([`MAX_HISTORY_SLOTS`]).
pub(crate) const MAX_FRICTIONAL_WALLS: usize = MAX_HISTORY_SLOTS;

/// Pair list, pair and wall histories, and the wall-slot map of one simulation.
#[derive(Debug, Clone)]
pub(crate) struct ContactState<H> {
    /// The half pair list (CSR) and its build reference.
    pub(crate) neighbours: NeighbourList,
    /// One history per listed pair: `pair_history[k]` belongs to pair `k` of the list.
    pub(crate) pair_history: Vec<H>,
    /// Wall histories, `wall_slots` per particle (particle-major): slot `s` of particle `i`
    /// at `i * wall_slots + s`, one slot per frictional wall of the geometry or per history
    /// group of walls (at least one).
    pub(crate) wall_history: Vec<H>,
    /// History slots per particle.
    pub(crate) wall_slots: usize,
    /// For each wall of the geometry (by `WallId`), its history slot (`geometry::NO_SLOT` when the wall
    /// is frictionless).
    pub(crate) slot_of: Vec<u16>,
    /// The pair list was built for other settings (a restore into a changed geometry): the
    /// next step rebuilds it whatever the displacement.
    pub(crate) stale_list: bool,
}

impl<H: HistoryData + Copy + Default + Send + Sync> ContactState<H> {
    /// No pairs yet, wall histories at rest for `n` particles, slots for `walls` (one per
    /// frictional wall outside a history group, one per group). Refuses more than
    /// [`MAX_FRICTIONAL_WALLS`] slots.
    pub(crate) fn new(walls: &[Wall], skin: f64, n: usize) -> Result<Self> {
        let (slot_of, frictional) = history_slots(walls);
        if frictional > MAX_FRICTIONAL_WALLS {
            return Err(Error::OutOfRange {
                name: "wall-history slots of the geometry (frictional walls outside a history group, plus \
                       groups)",
                value: frictional as f64,
                range: "[0, 64]",
            });
        }
        let wall_slots = frictional.max(1);
        Ok(ContactState {
            neighbours: NeighbourList::new(skin),
            pair_history: Vec::new(),
            wall_history: vec![H::default(); n * wall_slots],
            wall_slots,
            slot_of,
            stale_list: false,
        })
    }

    /// Reorders the per-particle wall histories as the particles were (`order[k]` is the old
    /// index of new particle `k`). The pair histories follow at the rebuild that comes with
    /// every reorder ([`NeighbourList::rebuild_reordered`]).
    pub(crate) fn permute(&mut self, order: &[u32]) {
        if self.wall_slots == 1 {
            crate::math::permute_vec(&mut self.wall_history, order);
        } else {
            crate::math::permute_chunks(&mut self.wall_history, order, self.wall_slots);
        }
    }

    /// The wall histories of the particles at `rows` (local indices), slot by slot, for a
    /// particle that moves to another process ([`Self::migrate_in`] installs them there).
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn migrate_out(&self, rows: &[u32]) -> Vec<H> {
        let s = self.wall_slots;
        rows.iter().flat_map(|&i| self.wall_history[i as usize * s..(i as usize + 1) * s].iter().copied()).collect()
    }

    /// Replaces the wall histories by `wall_history` (`wall_slots` per particle, in the new
    /// particle order), after the particles were redistributed; the pair list is rebuilt at
    /// the next step.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn migrate_in(&mut self, wall_history: Vec<H>) {
        debug_assert_eq!(wall_history.len() % self.wall_slots, 0, "whole particles of wall history");
        self.wall_history = wall_history;
    }

    /// Heap bytes of the pair list and the histories.
    pub(crate) fn memory_bytes(&self) -> usize {
        let h = std::mem::size_of::<H>();
        self.neighbours.memory_bytes()
            + (self.pair_history.capacity() + self.wall_history.capacity()) * h
            + 2 * self.slot_of.capacity()
    }

    /// Writes the pair list, then the pair and wall histories (the checkpoint's order).
    pub(crate) fn save(&self, w: &mut Writer) {
        self.neighbours.save(w);
        w.histories(&self.pair_history);
        w.histories(&self.wall_history);
    }

    /// Reads what [`Self::save`] wrote for `n` particles, with this state's skin and wall
    /// slots (changing nothing of `self`); [`Self::check_finite`] checks the values.
    pub(crate) fn read(&self, r: &mut Reader<'_>, n: usize) -> Result<Self> {
        let mut nl = NeighbourList::new(self.neighbours.skin());
        nl.load(r, n)?;
        let hl = H::LEN;
        let ph = r.f64s(Some(nl.len() * hl), "pair history")?;
        let wh = r.f64s(Some(n * self.wall_slots * hl), "wall history")?;
        // `count` histories of `hl` values each (a law without history stores none).
        let unpack = |values: &[f64], count: usize| -> Vec<H> {
            if hl == 0 { vec![H::default(); count] } else { values.chunks(hl).map(H::load).collect() }
        };
        Ok(ContactState {
            pair_history: unpack(&ph, nl.len()),
            wall_history: unpack(&wh, n * self.wall_slots),
            neighbours: nl,
            wall_slots: self.wall_slots,
            slot_of: self.slot_of.clone(),
            stale_list: false,
        })
    }

    /// Every stored tangential spring (as `length` reads it from a history, m) no longer than
    /// the pair's summed radii, or a wall contact's particle diameter (see
    /// [`crate::contact::ContactLaw::spring_length`]): a restore refuses a longer one, naming
    /// the particle ids.
    pub(crate) fn check_springs(&self, ids: &[u32], radii: &[f64], length: impl Fn(&H) -> Option<f64>) -> Result<()> {
        let (first, second) = (self.neighbours.first(), self.neighbours.second());
        let long = |i: usize, s: f64, limit: f64, what: &str| Error::CheckpointValue {
            id: Some(ids[i]),
            field: "tangential spring length (m)",
            value: s,
            range: format!("[0, {limit:.4e}] m: {what}"),
        };
        for (k, h) in self.pair_history.iter().enumerate() {
            let (i, j) = (first[k] as usize, second[k] as usize);
            let limit = radii[i] + radii[j];
            match length(h) {
                Some(s) if s.is_nan() || s > limit => {
                    return Err(long(i, s, limit, &format!("the summed radii of the pair with particle {}", ids[j])));
                }
                _ => {}
            }
        }
        for (k, h) in self.wall_history.iter().enumerate() {
            let i = k / self.wall_slots.max(1);
            let limit = 2.0 * radii[i];
            match length(h) {
                Some(s) if s.is_nan() || s > limit => {
                    return Err(long(i, s, limit, "the particle's diameter (a wall contact)"));
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Every history value and every reference position of the list finite (as a restore
    /// requires).
    pub(crate) fn check_finite(&self) -> Result<()> {
        let bad = |field, value: f64| Error::CheckpointValue { id: None, field, value, range: "finite numbers".into() };
        let mut values = Vec::with_capacity(H::LEN);
        for h in self.pair_history.iter().chain(&self.wall_history) {
            values.clear();
            h.store(&mut values);
            if let Some(&v) = values.iter().find(|v| !v.is_finite()) {
                return Err(bad("contact history", v));
            }
        }
        let reference = self.neighbours.reference().unwrap_or(&[]);
        if let Some(v) = reference.iter().flat_map(|x: &Vec3| x.iter().copied()).find(|v| !v.is_finite()) {
            return Err(bad("neighbour-list reference position", v));
        }
        Ok(())
    }
}
