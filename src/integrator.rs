//! Time integration: third-order Adams–Bashforth (the paper's scheme), velocity Verlet and
//! symplectic Euler.
//!
//! An [`Integrator`] advances positions, velocities and angular velocities by one step and
//! asks a [`ForceField`] for forces when it needs them, so each scheme decides at which
//! state the forces (and hence the tangential springs) are evaluated.
//!
//! Per-particle loops run in parallel over particles; each particle's update depends only on
//! its own data, so results are bitwise independent of the thread count.

use rayon::prelude::*;

use crate::checkpoint::{StateReader, StateWriter};
use crate::error::Result;
use crate::math::Vec3;
use crate::particles::Particles;

/// One particle as an integrator's update sees it, once the particle's forces are final.
#[derive(Debug)]
pub struct ParticleUpdate<'a> {
    /// Centre, m.
    pub position: &'a mut Vec3,
    /// Velocity, m/s.
    pub velocity: &'a mut Vec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: &'a mut Vec3,
    /// Total force, N.
    pub force: &'a Vec3,
    /// Torque about the centre, N m.
    pub torque: &'a Vec3,
    /// 1 / mass, 1/kg.
    pub inv_mass: f64,
    /// 1 / moment of inertia, 1/(kg m²).
    pub inv_inertia: f64,
}

/// Something that fills `particles.forces` and `particles.torques` (gravity included) for
/// the particles' current state.
pub trait ForceField {
    /// Evaluates forces (N) and torques (N m) on every particle for its current state,
    /// advancing the contact histories (tangential springs) by `history_dt` (s): the time
    /// that has passed since the last evaluation. An integrator that evaluates forces twice
    /// at one time level passes 0 for the second evaluation, so that springs stay at a
    /// consistent time level.
    fn compute(&mut self, particles: &mut Particles, history_dt: f64) -> Result<()>;

    /// Evaluates forces as [`ForceField::compute`] does, then calls `update` once for every
    /// particle `i`, with `extra[i]` (per-particle data of the integrator; `extra.len()`
    /// must equal the particle count). Returns whether every call returned `true`.
    ///
    /// A force field may update a group of particles as soon as their forces are final,
    /// while it still evaluates other groups (the simulation's engine does: it saves a pass
    /// over memory and a synchronisation of the threads per step), so `update` must read
    /// and write only its own particle. The update is applied to every particle even when
    /// an error is returned: an excessive overlap found during the evaluation is reported
    /// after the step completes.
    fn compute_and_update<T, U>(
        &mut self,
        particles: &mut Particles,
        history_dt: f64,
        extra: &mut [T],
        update: U,
    ) -> Result<bool>
    where
        T: Send,
        U: Fn(ParticleUpdate<'_>, &mut T) -> bool + Sync,
    {
        let r = self.compute(particles, history_dt);
        let ok = update_all(particles, extra, &update);
        r.map(|()| ok)
    }
}

/// Applies `update` to every particle in parallel (the default of
/// [`ForceField::compute_and_update`]).
pub(crate) fn update_all<T, U>(p: &mut Particles, extra: &mut [T], update: &U) -> bool
where
    T: Send,
    U: Fn(ParticleUpdate<'_>, &mut T) -> bool + Sync,
{
    assert_eq!(extra.len(), p.len(), "one extra item per particle");
    (
        p.positions.par_iter_mut(),
        p.velocities.par_iter_mut(),
        p.angular_velocities.par_iter_mut(),
        p.forces.par_iter(),
        p.torques.par_iter(),
        p.inv_masses.par_iter(),
        p.inv_inertias.par_iter(),
        extra.par_iter_mut(),
    )
        .into_par_iter()
        .with_min_len(MIN_LEN)
        .map(|(position, velocity, angular_velocity, force, torque, &inv_mass, &inv_inertia, e)| {
            update(ParticleUpdate { position, velocity, angular_velocity, force, torque, inv_mass, inv_inertia }, e)
        })
        .fold(|| true, |a, b| a & b)
        .reduce(|| true, |a, b| a & b)
}

/// A time-stepping scheme for translational and rotational motion of spheres.
pub trait Integrator: Clone + Send + Sync + std::fmt::Debug + 'static {
    /// True when [`Integrator::step`] itself reports non-finite state
    /// ([`crate::error::Error::NonFiniteState`]); otherwise the simulation checks after each step.
    const CHECKS_FINITE: bool = false;
    /// True when nothing moves the particles after the step's
    /// [`ForceField::compute_and_update`] returns: the simulation then takes the next step's
    /// rebuild test from the displacement measured in that pass instead of a pass of its own.
    /// Leave it `false` unless that holds, or the neighbour list may go stale.
    const UPDATE_ENDS_STEP: bool = false;
    /// True when the step's first force evaluation sees the positions the step started
    /// from (nothing moves before it): the simulation's rebuild test at the start of the
    /// step then also covers that evaluation. `false` (velocity Verlet, whose drift comes
    /// first) makes the evaluation test the moved positions itself.
    const FORCES_BEFORE_MOVING: bool = false;
    /// Whether the positions at a force evaluation are a whole increment v_t dt ahead of the
    /// springs' last (velocity Verlet and symplectic Euler evaluate at x_{n+1} with the
    /// velocity that moved them there, so the explicit spring update already keeps springs
    /// and positions level) — `Some(true)` —, or level with them, so that the law's
    /// midpoint update ([`crate::contact::TangentialUpdate::Midpoint`]) is the second-order
    /// one (Adams–Bashforth, whose velocities and positions share a time) — `Some(false)`.
    /// The builder refuses the midpoint update with an integrator that says `Some(true)`:
    /// there it lags the spring half a step behind the positions, a dashpot of −k_t dt/2
    /// that takes 19 % off a sticking contact's damping at η_t = 0.05. `None` (the
    /// default): not known, not checked.
    fn positions_lead_springs(&self) -> Option<bool> {
        None
    }
    /// Short name, for output.
    fn name(&self) -> &'static str;
    /// Advances `particles` by `dt` (s), calling `forces` as the scheme requires.
    fn step<F: ForceField>(&mut self, particles: &mut Particles, forces: &mut F, dt: f64) -> Result<()>;
    /// Forgets any history (after the state was changed from outside).
    fn reset(&mut self);
    /// Reorders per-particle history along with the particles: the particle at index
    /// `order[k]` moved to index `k` (as the simulation reorders its particles by cell).
    fn permute(&mut self, order: &[u32]);
    /// Approximate heap memory held, bytes.
    fn memory_bytes(&self) -> usize {
        0
    }
    /// Writes the integrator's history to a checkpoint.
    fn save(&self, w: &mut StateWriter<'_>);
    /// Reads what [`Integrator::save`] wrote, for `n` particles.
    fn load(&mut self, r: &mut StateReader<'_, '_>, n: usize) -> Result<()>;
    /// Values of per-particle history kept per particle (for moving particles between the
    /// processes of the `mpi` feature's domain). The default, 0, is right for a scheme with
    /// no per-particle history (velocity Verlet, symplectic Euler); a scheme that keeps one
    /// must implement this and the two methods below to run under `mpi`.
    fn particle_state_len(&self) -> usize {
        0
    }
    /// Appends [`Self::particle_state_len`] values for each of the `n` particles, in
    /// particle order (zeros for a history not started yet).
    fn particle_state(&self, n: usize, out: &mut Vec<f64>) {
        let _ = (n, out);
    }
    /// Replaces the per-particle history by `values`, as [`Self::particle_state`] wrote
    /// them, for `n` particles (the scheme's other state, such as its order, is kept).
    fn set_particle_state(&mut self, values: &[f64], n: usize) {
        let _ = (values, n);
    }
}

/// A sum that is finite exactly when every component of x, v and w is finite (NaN and
/// infinity propagate; finite values this large do not occur in a validated scene), so
/// the non-finite check costs a few additions per particle.
#[inline(always)]
fn finite_sum(x: &Vec3, v: &Vec3, w: &Vec3) -> f64 {
    // Multiplying by zero turns every finite value into 0 and keeps NaN/inf as NaN.
    ((x.x + x.y + x.z) + (v.x + v.y + v.z) + (w.x + w.y + w.z)) * 0.0
}

/// Reports the first particle (by index) with a non-finite position, velocity or angular
/// velocity as [`crate::error::Error::NonFiniteState`] (step 0: the simulation fills in the step).
pub(crate) fn first_non_finite(p: &Particles) -> Result<()> {
    for i in 0..p.len() {
        for (what, v) in [
            ("position", &p.positions[i]),
            ("velocity", &p.velocities[i]),
            ("angular velocity", &p.angular_velocities[i]),
        ] {
            if !crate::math::is_finite(v) {
                return Err(crate::error::Error::NonFiniteState { id: p.ids[i], what, step: 0 });
            }
        }
    }
    Ok(())
}

/// Minimum particles per parallel work item.
const MIN_LEN: usize = 512;

/// Third-order Adams–Bashforth for x, v and ω:
///
/// y_{n+1} = y_n + dt (23 f_n − 16 f_{n−1} + 5 f_{n−2}) / 12
///
/// with f = v for positions, F/m for velocities and τ/I for angular velocities. The scheme
/// bootstraps honestly: forward Euler on the first step, AB2 on the second, AB3 from then on.
#[derive(Debug, Clone, Default)]
pub struct AdamsBashforth3 {
    /// Per particle: pairs [a, a, v, v, α, α]; slot `newer` of each pair holds the value
    /// at step n−1, the other slot the value at n−2 (a ring of two, so a step writes three
    /// vectors instead of shifting six).
    pub(crate) history: Vec<[Vec3; 6]>,
    /// Steps taken since the last reset (saturates at 2).
    pub(crate) level: u8,
    /// Which slot (0 or 1) of each pair holds step n−1.
    pub(crate) newer: u8,
}

impl AdamsBashforth3 {
    /// A fresh integrator with no history.
    pub fn new() -> Self {
        Self::default()
    }
    /// Order of the next step: 1 (Euler), 2 or 3.
    pub fn next_order(&self) -> u8 {
        self.level + 1
    }
}

#[inline(always)]
fn ab(level: u8, f0: &Vec3, f1: &Vec3, f2: &Vec3) -> Vec3 {
    match level {
        0 => *f0,
        1 => (f0 * 3.0 - f1) * 0.5,
        _ => (f0 * 23.0 - f1 * 16.0 + f2 * 5.0) * (1.0 / 12.0),
    }
}

/// One particle's AB3 update with n−1 in slot `P1` and n−2 in slot `P2` of each pair.
#[inline(always)]
fn ab3_update<const P1: usize, const P2: usize>(level: u8, dt: f64, s: ParticleUpdate<'_>, h: &mut [Vec3; 6]) -> bool {
    let a = s.force * s.inv_mass;
    let alpha = s.torque * s.inv_inertia;
    let dx = ab(level, s.velocity, &h[2 + P1], &h[2 + P2]);
    let dv = ab(level, &a, &h[P1], &h[P2]);
    let dw = ab(level, &alpha, &h[4 + P1], &h[4 + P2]);
    h[P2] = a;
    h[2 + P2] = *s.velocity;
    h[4 + P2] = alpha;
    *s.position += dx * dt;
    *s.velocity += dv * dt;
    *s.angular_velocity += dw * dt;
    finite_sum(s.position, s.velocity, s.angular_velocity).is_finite()
}

impl Integrator for AdamsBashforth3 {
    fn positions_lead_springs(&self) -> Option<bool> {
        Some(false)
    }

    const CHECKS_FINITE: bool = true;
    const UPDATE_ENDS_STEP: bool = true;
    const FORCES_BEFORE_MOVING: bool = true;

    fn name(&self) -> &'static str {
        "adams-bashforth-3"
    }

    fn step<F: ForceField>(&mut self, p: &mut Particles, forces: &mut F, dt: f64) -> Result<()> {
        let n = p.len();
        if self.history.len() != n {
            self.history = vec![[Vec3::zeros(); 6]; n];
            self.level = 0;
            self.newer = 0;
        }
        let level = self.level;
        // n−1 in slot `newer`, n−2 in the other; this step's values overwrite n−2. The slot
        // is a constant in each of the two inlined updates (a branch that never changes
        // within a step).
        let newer = self.newer;
        let h = &mut self.history;
        // Full order (every step but the first two) with the slot as a constant.
        let r = match (level, newer) {
            (2, 0) => forces.compute_and_update(p, dt, h, |s, h| ab3_update::<0, 1>(2, dt, s, h)),
            (2, _) => forces.compute_and_update(p, dt, h, |s, h| ab3_update::<1, 0>(2, dt, s, h)),
            _ => forces.compute_and_update(p, dt, h, |s, h| {
                if newer == 0 { ab3_update::<0, 1>(level, dt, s, h) } else { ab3_update::<1, 0>(level, dt, s, h) }
            }),
        };
        // The update ran for every particle even if an error is reported.
        self.level = (level + 1).min(2);
        self.newer = 1 - newer;
        if r? { Ok(()) } else { first_non_finite(p) }
    }

    fn reset(&mut self) {
        self.history.clear();
        self.level = 0;
        self.newer = 0;
    }

    fn permute(&mut self, order: &[u32]) {
        if self.history.len() == order.len() {
            crate::particles::permute_vec(&mut self.history, order);
        }
    }

    fn memory_bytes(&self) -> usize {
        self.history.capacity() * std::mem::size_of::<[Vec3; 6]>()
    }

    fn particle_state_len(&self) -> usize {
        18
    }

    fn particle_state(&self, n: usize, out: &mut Vec<f64>) {
        if self.history.len() != n {
            out.resize(out.len() + 18 * n, 0.0);
            return;
        }
        // The canonical order of `save`.
        let (p1, p2) = (self.newer as usize, 1 - self.newer as usize);
        for h in &self.history {
            for v in [h[p1], h[p2], h[2 + p1], h[2 + p2], h[4 + p1], h[4 + p2]] {
                out.extend_from_slice(v.as_slice());
            }
        }
    }

    fn set_particle_state(&mut self, values: &[f64], n: usize) {
        debug_assert_eq!(values.len(), 18 * n);
        let v = |k: usize| Vec3::new(values[k], values[k + 1], values[k + 2]);
        self.history = (0..n).map(|i| std::array::from_fn(|s| v(18 * i + 3 * s))).collect();
        self.newer = 0;
    }

    fn save(&self, w: &mut StateWriter<'_>) {
        w.u64(self.level as u64);
        // Canonical order [a_{n−1}, a_{n−2}, v_{n−1}, v_{n−2}, α_{n−1}, α_{n−2}].
        let (p1, p2) = (self.newer as usize, 1 - self.newer as usize);
        let flat = self.history.iter().flat_map(|h| [h[p1], h[p2], h[2 + p1], h[2 + p2], h[4 + p1], h[4 + p2]]);
        w.0.vecs_from(6 * self.history.len(), flat);
    }

    fn load(&mut self, r: &mut StateReader<'_, '_>, n: usize) -> Result<()> {
        let level = r.u64()?;
        if level > 2 {
            return Err(crate::error::Error::checkpoint(format!("Adams-Bashforth level {level}")));
        }
        let flat = r.vecs(None, "AB3 history")?;
        if !(flat.is_empty() || flat.len() == 6 * n) {
            return Err(crate::error::Error::checkpoint(format!(
                "AB3 history for {} particles, expected {n}",
                flat.len() / 6
            )));
        }
        // A finite state with a NaN history would fail only at the first step.
        if let Some(k) = flat.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(crate::error::Error::checkpoint(format!(
                "AB3 history: a non-finite value for the particle at index {} (entry {})",
                k / 6,
                k % 6
            )));
        }
        self.level = level as u8;
        self.history = flat.chunks(6).map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]]).collect();
        self.newer = 0;
        Ok(())
    }
}

/// Velocity Verlet (kick–drift–kick), as in LAMMPS and LIGGGHTS: forces are evaluated at the
/// new positions with the half-step velocities.
///
/// The tangential springs advance once per step, by v_t(n+½) dt at the evaluation after the
/// drift: that increment spans exactly the displacement from x_n to x_{n+1}, so springs and
/// positions stay at the same time level. The very first evaluation (before any drift) does
/// not advance them. Evaluating the spring with v_n, or advancing it at both force calls of a
/// step, is the classic pitfall (an O(dt) spring error).
#[derive(Debug, Clone, Default)]
pub struct VelocityVerlet {
    have_forces: bool,
}

impl VelocityVerlet {
    /// A fresh integrator.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Symplectic (semi-implicit) Euler, common in DEM codes: v_{n+1} = v_n + dt F(x_n, v_n)/m,
/// then x_{n+1} = x_n + dt v_{n+1} (likewise ω). First order, one force evaluation per step,
/// no history; the springs advance by v_t(n) dt.
#[derive(Debug, Clone, Default)]
pub struct SymplecticEuler;

impl SymplecticEuler {
    /// A new integrator.
    pub fn new() -> Self {
        SymplecticEuler
    }
}

impl Integrator for SymplecticEuler {
    fn positions_lead_springs(&self) -> Option<bool> {
        Some(true)
    }

    const CHECKS_FINITE: bool = true;
    const UPDATE_ENDS_STEP: bool = true;
    const FORCES_BEFORE_MOVING: bool = true;

    fn name(&self) -> &'static str {
        "symplectic-euler"
    }

    fn step<F: ForceField>(&mut self, p: &mut Particles, forces: &mut F, dt: f64) -> Result<()> {
        let mut none = vec![(); p.len()];
        let finite = forces.compute_and_update(p, dt, &mut none, |mut s, _| {
            // x, v_{n+1} and ω finite implies x + v_{n+1} dt finite: check before the drift.
            let finite = kick_one(&mut s, dt);
            *s.position += *s.velocity * dt;
            finite
        })?;
        if finite { Ok(()) } else { first_non_finite(p) }
    }

    fn reset(&mut self) {}

    fn permute(&mut self, _order: &[u32]) {}

    fn save(&self, _w: &mut StateWriter<'_>) {}

    fn load(&mut self, _r: &mut StateReader<'_, '_>, _n: usize) -> Result<()> {
        Ok(())
    }
}

/// x += v dt.
fn drift(p: &mut Particles, dt: f64) {
    p.positions.par_iter_mut().zip(p.velocities.par_iter()).with_min_len(MIN_LEN).for_each(|(x, v)| *x += v * dt);
}

/// v += F/m · h, ω += τ/I · h; returns whether the state is finite afterwards.
fn kick(p: &mut Particles, half_dt: f64) -> bool {
    update_all(p, &mut vec![(); p.len()], &|mut s: ParticleUpdate<'_>, _: &mut ()| kick_one(&mut s, half_dt))
}

/// One particle's kick (see [`kick`]).
#[inline(always)]
fn kick_one(s: &mut ParticleUpdate<'_>, h: f64) -> bool {
    *s.velocity += s.force * (s.inv_mass * h);
    *s.angular_velocity += s.torque * (s.inv_inertia * h);
    finite_sum(s.position, s.velocity, s.angular_velocity).is_finite()
}

impl Integrator for VelocityVerlet {
    fn positions_lead_springs(&self) -> Option<bool> {
        Some(true)
    }

    const CHECKS_FINITE: bool = true;
    const UPDATE_ENDS_STEP: bool = true;

    fn name(&self) -> &'static str {
        "velocity-verlet"
    }

    fn step<F: ForceField>(&mut self, p: &mut Particles, forces: &mut F, dt: f64) -> Result<()> {
        if !self.have_forces {
            forces.compute(p, 0.0)?;
            self.have_forces = true;
        }
        let _ = kick(p, 0.5 * dt);
        drift(p, dt);
        let mut none = vec![(); p.len()];
        let finite = forces.compute_and_update(p, dt, &mut none, |mut s, _| kick_one(&mut s, 0.5 * dt))?;
        if finite { Ok(()) } else { first_non_finite(p) }
    }

    fn reset(&mut self) {
        self.have_forces = false;
    }

    fn permute(&mut self, _order: &[u32]) {}

    fn save(&self, w: &mut StateWriter<'_>) {
        w.u64(self.have_forces as u64);
    }

    fn load(&mut self, r: &mut StateReader<'_, '_>, _n: usize) -> Result<()> {
        // A flag: 0 or 1, as `save` writes it; anything else is a damaged checkpoint.
        self.have_forces = match r.u64()? {
            0 => false,
            1 => true,
            v => {
                return Err(crate::error::Error::checkpoint(format!(
                    "velocity Verlet: forces flag {v}, expected 0 or 1"
                )));
            }
        };
        Ok(())
    }
}
