//! A contact law per species pair: any law, its parameters looked up from the two species of
//! each contact.

use super::{CollisionScale, ContactLaw, Kinematics};
use crate::error::{Error, Result};
use crate::math::Vec3;

/// One law of type `L` per species pair (and per species against the walls), chosen for each
/// contact from the two bodies' species ([`Kinematics::species`]).
///
/// The table is symmetric: the law of pair (a, b) is the law of (b, a). Every entry starts as
/// the law given to [`PairTable::new`]; [`PairTable::pair`] and [`PairTable::wall`] set
/// entries one by one, and [`PairTable::from_species`] builds all of them from per-species
/// properties through a mixing rule (for Hertz–Mindlin, [`super::HertzMindlin::mixed`]).
/// A scene with one species does not need a table: the law itself is the table of one
/// species, and costs nothing more.
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::contact::PairTable;
///
/// // Two species; the unlike pair slides more easily, and species 1 grips the walls less.
/// let law = PairTable::new(2, LinearSpringDashpot::table1())
///     .pair(0, 1, LinearSpringDashpot { mu: 0.3, ..LinearSpringDashpot::table1() })
///     .wall(1, LinearSpringDashpot { mu: 0.2, ..LinearSpringDashpot::table1() });
/// assert_eq!(law.get(1, 0).mu, 0.3);
/// assert_eq!(law.get_wall(1).mu, 0.2);
/// let sim = SimulationBuilder::new()
///     .geometry(Drum::capped(0.03, 0.03, rpm(10.0)))
///     .law(law)
///     .species(Species::new("a", 2500.0, SizeDistribution::monodisperse(3e-3)))
///     .species(Species::new("b", 2500.0, SizeDistribution::monodisperse(3e-3)))
///     .fill(Fill::lattice(200))
///     .threads(1)
///     .build()?;
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Clone, PartialEq)]
pub struct PairTable<L> {
    /// Number of species n (at most MAX_SPECIES + 1: a larger request is kept in
    /// `requested` for the error and clamped here, so that no index arithmetic overflows).
    count: usize,
    /// The species count asked of `new`, for the error that refuses more than MAX_SPECIES.
    requested: usize,
    /// (n + 1) × (n + 1) laws, row-major; row and column n are the walls.
    laws: Vec<L>,
    /// A species named by `pair` or `wall` beyond the table (refused by `validate`).
    beyond: Option<u16>,
}

/// The derived text of before `requested` was kept (a checkpoint's scene fingerprint holds
/// it, so that older checkpoints still restore); `requested` is shown only for a table
/// refused for its size, where it differs from `count`.
impl<L: std::fmt::Debug> std::fmt::Debug for PairTable<L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("PairTable");
        d.field("count", &self.count);
        if self.requested != self.count {
            d.field("requested", &self.requested);
        }
        d.field("laws", &self.laws).field("beyond", &self.beyond).finish()
    }
}

impl<L: ContactLaw> PairTable<L> {
    /// A table for species 0..`count` with every pair (and every species against the walls)
    /// given `law`. `count` is at least 1; more than [`PairTable::MAX_SPECIES`] species are
    /// refused at build (the table holds (count + 1)² laws): such a table holds `law` alone,
    /// which [`get`](Self::get) returns for every pair, and ignores `pair` and `wall`.
    pub fn new(count: usize, law: L) -> Self {
        let requested = count.max(1);
        let count = requested.min(Self::MAX_SPECIES + 1);
        let side = count + 1;
        let len = if count <= Self::MAX_SPECIES { side * side } else { 1 };
        PairTable { count, requested, laws: vec![law; len], beyond: None }
    }

    /// The most species a table covers.
    pub const MAX_SPECIES: usize = 4095;

    /// A table built from one value per species (`props[k]` for species k) and the walls'
    /// (`wall`), with `mix(a, b)` giving the law of a pair (and `mix(a, wall)` of a species
    /// against the walls); the first error of `mix` is returned.
    ///
    /// ```
    /// use drumdem::contact::{HertzMindlin, Material, PairTable};
    /// let glass = Material::new("glass", 5e6, 0.45, 0.9, 0.5);
    /// let steel_shot = Material::new("steel shot", 2e7, 0.3, 0.7, 0.3);
    /// let wall = Material::new("drum steel", 2e8, 0.3, 0.8, 0.4);
    /// let law = PairTable::from_species(&[glass, steel_shot], &wall, HertzMindlin::mixed)?;
    /// assert_eq!(law.species_count(), 2);
    /// assert!((law.get(0, 1).restitution() - 0.8).abs() < 1e-12);
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn from_species<P>(props: &[P], wall: &P, mix: impl Fn(&P, &P) -> Result<L>) -> Result<Self> {
        let count = props.len().max(1);
        if count > Self::MAX_SPECIES {
            return Err(Error::OutOfRange {
                name: "species of the pair table",
                value: count as f64,
                range: "[1, 4095] (PairTable::MAX_SPECIES)",
            });
        }
        let side = count + 1;
        let at = |k: usize| if k < props.len() { &props[k] } else { wall };
        let mut laws = Vec::with_capacity(side * side);
        for a in 0..side {
            for b in 0..side {
                laws.push(mix(at(a), at(b))?);
            }
        }
        Ok(PairTable { count, requested: count, laws, beyond: None })
    }

    /// The number of species the table covers.
    pub fn species_count(&self) -> usize {
        self.requested
    }

    /// The same table with the law of pair (`a`, `b`) (and (`b`, `a`)) set to `law`. A
    /// species beyond the table is refused at build.
    pub fn pair(mut self, a: u16, b: u16, law: L) -> Self {
        let (a, b) = (usize::from(a), usize::from(b));
        let side = self.count + 1;
        if self.laws.len() != side * side {
            // Over MAX_SPECIES: refused at build whatever is set.
        } else if a < self.count && b < self.count {
            self.laws[a * side + b] = law.clone();
            self.laws[b * side + a] = law;
        } else {
            self.beyond = Some(a.max(b) as u16);
        }
        self
    }

    /// The same table with the law of species `a` against every wall set to `law`.
    pub fn wall(mut self, a: u16, law: L) -> Self {
        let a = usize::from(a);
        let side = self.count + 1;
        if self.laws.len() != side * side {
            // Over MAX_SPECIES: refused at build whatever is set.
        } else if a < self.count {
            self.laws[a * side + self.count] = law.clone();
            self.laws[self.count * side + a] = law;
        } else {
            self.beyond = Some(a as u16);
        }
        self
    }

    /// The law of pair (`a`, `b`); [`Kinematics::WALL_SPECIES`] (or any species beyond the
    /// table) reads the walls' row.
    #[inline(always)]
    pub fn get(&self, a: u16, b: u16) -> &L {
        &self.laws[self.index(a, b)]
    }

    /// The law of species `a` against the walls.
    pub fn get_wall(&self, a: u16) -> &L {
        self.get(a, Kinematics::WALL_SPECIES)
    }

    #[inline(always)]
    fn index(&self, a: u16, b: u16) -> usize {
        // Within the laws for any table (one law only when over MAX_SPECIES).
        entry_index(self.count, a, b).min(self.laws.len() - 1)
    }

    /// The law of the contact `k`.
    #[inline(always)]
    fn law(&self, k: &Kinematics) -> &L {
        self.get(k.species[0], k.species[1])
    }

    /// Every entry, row-major ((n + 1)² laws; one law for a table refused for its size).
    pub(crate) fn entries(&self) -> &[L] {
        &self.laws
    }

    /// The species count n the entries cover (clamped: see `requested`).
    pub(crate) fn covered(&self) -> usize {
        self.count
    }

    /// `choice(entry)` when every entry gives the same, else `None`.
    pub(super) fn common<T: PartialEq>(&self, choice: impl Fn(&L) -> T) -> Option<T> {
        let first = choice(self.laws.first()?);
        self.laws[1..].iter().all(|l| choice(l) == first).then_some(first)
    }

    fn name(&self, a: usize, b: usize) -> String {
        let one = |k: usize| if k == self.count { "the walls".to_string() } else { format!("species {k}") };
        format!("pair {} – {}", one(a), one(b))
    }
}

/// The row-major entry of pair (`a`, `b`) in a table of `n` species, a species beyond the
/// table (the walls' [`Kinematics::WALL_SPECIES`] among them) reading row or column n.
#[inline(always)]
pub(super) fn entry_index(n: usize, a: u16, b: u16) -> usize {
    let (a, b) = (usize::from(a).min(n), usize::from(b).min(n));
    a * (n + 1) + b
}

impl<L: ContactLaw> ContactLaw for PairTable<L> {
    type History = L::History;
    const NEEDS_IDS: bool = L::NEEDS_IDS;
    const NEEDS_SPECIES: bool = true;
    const HAS_TORQUE: bool = L::HAS_TORQUE;
    const HAS_REACH: bool = L::HAS_REACH;

    #[inline(always)]
    fn force(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> Vec3 {
        self.law(k).force(k, history, dt)
    }

    #[inline(always)]
    fn force_and_torque(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> (Vec3, Vec3) {
        self.law(k).force_and_torque(k, history, dt)
    }

    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        self.law(k).normal_force(k)
    }

    fn normal_stiffness(&self, k: &Kinematics) -> f64 {
        self.law(k).normal_stiffness(k)
    }

    /// The largest reach of any entry.
    fn reach(&self) -> f64 {
        self.laws.iter().map(|l| l.reach()).fold(0.0, f64::max)
    }

    /// The entries' law type chooses ([`ContactLaw::visit_fixed_table`]).
    #[inline(always)]
    fn visit_fixed<V: super::LawVisitor<Self::History>>(&self, visitor: V) -> V::Output {
        L::visit_fixed_table(self, visitor)
    }

    fn tangential_stiffness(&self, k: &Kinematics) -> Option<f64> {
        self.law(k).tangential_stiffness(k)
    }

    /// Midpoint if any entry is.
    fn tangential_update(&self) -> Option<super::TangentialUpdate> {
        let mut updates = self.laws.iter().filter_map(|l| l.tangential_update());
        let first = updates.next()?;
        Some(if updates.any(|u| u == super::TangentialUpdate::Midpoint) {
            super::TangentialUpdate::Midpoint
        } else {
            first
        })
    }

    /// Every entry shares one history type; the first entry's reading of it.
    fn spring_length(&self, history: &Self::History) -> Option<f64> {
        self.laws.first().and_then(|l| l.spring_length(history))
    }

    /// The shortest collision time of any entry at the scale `c` (the check is then as strict
    /// as the stiffest pair).
    fn collision_time(&self, c: &CollisionScale) -> f64 {
        self.laws.iter().map(|l| l.collision_time(c)).fold(f64::INFINITY, f64::min)
    }

    /// Checks every entry, naming the pair of the first bad one.
    fn validate(&self) -> Result<()> {
        let side = self.count + 1;
        if self.count > Self::MAX_SPECIES || self.laws.len() != side * side {
            return Err(Error::OutOfRange {
                name: "species of the pair table",
                value: self.requested as f64,
                range: "[1, 4095] (PairTable::MAX_SPECIES)",
            });
        }
        if let Some(s) = self.beyond {
            return Err(Error::OutOfLimit {
                name: "species named by the pair table's pair() or wall()",
                value: f64::from(s),
                range: format!("[0, {}]: the species PairTable::new was given", self.count - 1),
            });
        }
        for a in 0..side {
            for b in a..side {
                self.laws[a * side + b]
                    .validate()
                    .map_err(|e| Error::InPair { pair: self.name(a, b), error: Box::new(e) })?;
            }
        }
        Ok(())
    }

    fn check_species(&self, count: usize) -> Result<()> {
        if count > self.count {
            return Err(Error::InvalidPair {
                pair: format!("species {}", count - 1),
                field: "entry in the contact law's pair table (its species count)",
                value: self.count as f64,
                range: format!("[{count}, 4095]: the table covers species 0 to {}", self.count - 1),
            });
        }
        Ok(())
    }
}
