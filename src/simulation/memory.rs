//! The memory a simulation will need, estimated from its settings before anything large is
//! allocated (the fill's sites and particles, the particle state, the pair list and its
//! histories, the integrator's history, the initial overlap check), and the limit it is
//! held to: the machine's available memory, or the builder's
//! [`crate::SimulationBuilder::memory_limit`].

use crate::error::{Error, Result};

/// Half-list pairs per particle the estimate assumes, for a bed of spheres of diameter d
/// searched to d + skin: 4 ((d + skin)/d)³, the centres within d + skin of one another in a
/// space-filling packing (8 ((d + skin)/d)³ at a volume fraction of 1), halved; a random
/// close packing (0.64) with its peak of neighbours at contact holds fewer (5.3 for Table 1's
/// sizes and skin; its drum lists 1.5 pairs per particle 20 ms after the lattice start,
/// `tests/memory.rs`).
fn pairs_per_particle(r_max: f64, skin: f64) -> f64 {
    let ratio = (2.0 * r_max + skin) / (2.0 * r_max);
    4.0 * ratio.powi(3)
}

/// What a scene needs, by part, in bytes.
#[derive(Debug, Clone)]
pub(crate) struct Estimate {
    /// The particle count.
    pub(crate) particles: usize,
    /// Each part: (what, bytes).
    pub(crate) parts: Vec<(&'static str, f64)>,
}

impl Estimate {
    /// The sum of the parts, bytes.
    pub(crate) fn total(&self) -> f64 {
        self.parts.iter().map(|(_, b)| b).sum()
    }

    /// The parts as text, in GB (10⁹ bytes) with 4 digits after the point.
    fn breakdown(&self) -> String {
        self.parts
            .iter()
            .filter(|(_, b)| *b > 0.0)
            .map(|(what, b)| format!("{what} {}", gigabytes(*b)))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// `b` bytes as GB with 4 digits after the point.
fn gigabytes(b: f64) -> String {
    format!("{:.4} GB", b / 1e9)
}

/// The settings the estimate reads.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scale {
    /// Particles in all (explicit and fill).
    pub(crate) particles: usize,
    /// Largest radius, m.
    pub(crate) r_max: f64,
    /// Verlet skin, m.
    pub(crate) skin: f64,
    /// Bytes of one contact's history.
    pub(crate) history_bytes: usize,
    /// Wall-history slots per particle.
    pub(crate) wall_slots: usize,
    /// Values of integrator history per particle (f64 each).
    pub(crate) integrator_values: usize,
    /// Lattice sites the fill lists (an upper bound; 0 without a lattice fill).
    pub(crate) lattice_sites: f64,
}

/// The estimate for `s`: every array the build and the first steps allocate, at its size
/// (a vector is 24 bytes).
pub(crate) fn estimate(s: &Scale) -> Estimate {
    let n = s.particles as f64;
    // A particle has at most n − 1 partners (tiny spheres with a wide skin).
    let pairs = n * pairs_per_particle(s.r_max, s.skin).min(0.5 * (n - 1.0).max(0.0));
    let h = s.history_bytes as f64;
    let init = std::mem::size_of::<crate::particles::ParticleInit>() as f64;
    let parts = vec![
        // The explicit particles and the fill's, collected into one list of inputs, while
        // the lattice's sites are listed.
        ("fill sites", 24.0 * s.lattice_sites),
        ("particle inputs", 2.0 * init * n),
        ("particle state", crate::particles::Particles::COLUMN_BYTES as f64 * n),
        ("initial overlap check", 16.0 * n),
        ("integrator history", 8.0 * s.integrator_values as f64 * n),
        // Rows, spare rows, cells, sorted order, the cell starts (4 cells per particle),
        // reference and unwrapped positions, the sort's permutation and one column copy.
        ("neighbour cells", n * (4.0 * 4.0 + 4.0 * 4.0 + 2.0 * 24.0 + 4.0 + 24.0)),
        // Both members, the spare partners, the history and its spare, and the per-block
        // touching lists of this and the last evaluation.
        ("pair list and contact histories", pairs * (3.0 * 4.0 + 2.0 * h + 2.0 * 4.0)),
        ("wall histories", n * s.wall_slots as f64 * h),
    ];
    Estimate { particles: s.particles, parts }
}

/// Where a memory limit comes from, and how much it allows (bytes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Limit {
    /// Bytes.
    pub(crate) bytes: f64,
    /// Its source, for the message.
    pub(crate) source: &'static str,
}

/// The memory this process may still take: the least of `MemAvailable` in `/proc/meminfo`
/// and, under a cgroup (v2) memory limit, that limit less the group's current use; `None`
/// where neither can be read (not Linux).
pub(crate) fn available() -> Option<Limit> {
    let mem = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| mem_available(&t));
    let group = cgroup_room();
    let cgroup = "the cgroup's memory.max less memory.current";
    match (mem, group) {
        (Some(m), Some(g)) if g < m => Some(Limit { bytes: g, source: cgroup }),
        (Some(m), _) => Some(Limit { bytes: m, source: "MemAvailable in /proc/meminfo" }),
        (None, Some(g)) => Some(Limit { bytes: g, source: cgroup }),
        (None, None) => None,
    }
}

/// `MemAvailable` of a `/proc/meminfo` text, bytes.
pub(crate) fn mem_available(meminfo: &str) -> Option<f64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let mut it = line.split_whitespace().skip(1);
    let value: f64 = it.next()?.parse().ok()?;
    match it.next() {
        Some("kB") => Some(value * 1024.0),
        None => Some(value),
        Some(_) => None,
    }
}

/// The room left under this process's cgroup v2 memory limit, bytes (`None` without one).
fn cgroup_room() -> Option<f64> {
    let own = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let path = own.lines().find_map(|l| l.strip_prefix("0::"))?;
    let dir = std::path::Path::new("/sys/fs/cgroup").join(path.trim_start_matches('/'));
    let max: f64 = std::fs::read_to_string(dir.join("memory.max")).ok()?.trim().parse().ok()?;
    let current: f64 = std::fs::read_to_string(dir.join("memory.current")).ok()?.trim().parse().ok()?;
    Some((max - current).max(0.0))
}

/// Refuses `e` when it exceeds `user` (bytes, the builder's limit) or what the machine has
/// available, naming the estimate, its parts, the limit and where the limit comes from.
pub(crate) fn check(e: &Estimate, user: Option<u64>, machine: Option<Limit>) -> Result<()> {
    let user = user.map(|b| Limit { bytes: b as f64, source: "the builder's memory_limit()" });
    let limit = match (user, machine) {
        (Some(u), Some(m)) => Some(if u.bytes <= m.bytes { u } else { m }),
        (u, m) => u.or(m),
    };
    let total = e.total();
    match limit {
        Some(l) if total > l.bytes => Err(Error::OutOfMemory {
            particles: e.particles,
            estimate: total,
            limit: l.bytes,
            source_of_limit: l.source,
            parts: e.breakdown(),
        }),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mem_available_is_read_in_bytes() {
        let text = "MemTotal:       24681184 kB\nMemFree:        19507720 kB\nMemAvailable:   24235600 kB\n";
        assert_eq!(mem_available(text), Some(24235600.0 * 1024.0));
        assert_eq!(mem_available("MemTotal: 5 kB\n"), None);
        assert_eq!(mem_available("MemAvailable: x kB\n"), None);
    }

    #[test]
    fn the_tighter_limit_is_the_one_named() {
        let e = Estimate { particles: 10, parts: vec![("particle state", 2e9)] };
        let machine = Some(Limit { bytes: 1e9, source: "MemAvailable in /proc/meminfo" });
        let err = check(&e, Some(4 << 30), machine).unwrap_err().to_string();
        assert!(err.contains("MemAvailable") && err.contains("2.0000 GB") && err.contains("1.0000 GB"), "{err}");
        let err = check(&e, Some(1 << 29), machine).unwrap_err().to_string();
        assert!(err.contains("memory_limit()") && err.contains("0.5369 GB"), "{err}");
        assert!(check(&e, None, Some(Limit { bytes: 3e9, source: "x" })).is_ok());
        assert!(check(&e, None, None).is_ok());
    }

    #[test]
    fn a_tiny_sphere_with_a_wide_skin_has_at_most_n_minus_1_partners() {
        let s = Scale {
            particles: 3,
            r_max: 1e-120,
            skin: 3e-4,
            history_bytes: 24,
            wall_slots: 1,
            integrator_values: 18,
            lattice_sites: 0.0,
        };
        let e = estimate(&s);
        assert!(e.total().is_finite() && e.total() < 1e4, "{e:?}");
    }
}
