//! Contact laws: the force between two touching bodies, and its per-contact history.
//!
//! A [`ContactLaw`] turns the kinematics of one contact ([`Kinematics`]: normal, overlap,
//! relative velocity of the contact points, effective mass) into the force on body *i*,
//! updating the contact's history. It never searches for contacts: the neighbour list
//! ([`crate::neighbour`]) hands it candidate pairs and the kernels here reject those that do
//! not touch.
//!
//! # Conventions
//! * **n** = (x_i − x_j)/|x_i − x_j| points from j to i (from the wall into the particle).
//! * δ_n = r_i + r_j − |x_i − x_j| > 0 in contact.
//! * Lever arms run from each centre to the contact point, the middle of the overlap:
//!   a_i = r_i − δ_n/2, a_j = r_j − δ_n/2 (a_i + a_j = |x_i − x_j|). With these arms the
//!   torques conserve angular momentum exactly and the work of the tangential force equals
//!   **F**_t · **v**_t. (`SCENE.md` writes r_i; the difference is of order δ_n/r ≈ 1 %.)
//! * **v** = (v_i − v_j) − (a_i ω_i + a_j ω_j) × **n** is the velocity of i's contact point
//!   relative to j's; v_n = **v**·**n** < 0 while approaching.
//! * Torques: τ_i = −a_i **n** × **F**, τ_j = −a_j **n** × **F**, with **F** the force on i.
//!
//! The paper's law is [`LinearSpringDashpot`] (Eqs. 1–2 of Third et al. 2010), in
//! `contact/linear.rs`: the **tangential spring** is [`LinearSpringDashpot`]'s
//! `ContactLaw::force` with [`project_spring`]. A new law is a new file beside it that
//! implements [`ContactLaw`]; the engine calls it through the batched kernels, monomorphised
//! for the law, so it costs nothing when a scene does not use it.

mod linear;

pub use linear::{CoulombCap, LinearSpringDashpot, cutoff_collision, project_spring};

use crate::engine::{pair_kernel, wall_kernel};
use crate::error::Result;
use crate::math::Vec3;

/// What a contact law needs to know about one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Unit normal from j to i (from the wall into the particle).
    pub normal: Vec3,
    /// Overlap δ_n > 0, m.
    pub overlap: f64,
    /// Velocity of i's contact point relative to j's, m/s.
    pub velocity: Vec3,
    /// Effective mass m_ij (1/m_ij = 1/m_i + 1/m_j; m_i for a wall), kg.
    pub effective_mass: f64,
}

/// A contact force law with per-contact history.
///
/// Implementations must return the force on body *i* and keep their history consistent:
/// the history of a new contact is `History::default()`, and the engine resets it to the
/// default when the contact ends.
pub trait ContactLaw: Clone + Send + Sync + std::fmt::Debug + 'static {
    /// State carried by one contact from step to step (the tangential spring, or `()`).
    type History: Copy + Default + PartialEq + Send + Sync + std::fmt::Debug + crate::checkpoint::HistoryData + 'static;

    /// Force on body i (N) for a frictional contact, advancing `history` by `dt` (s).
    fn force(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> Vec3;

    /// Normal force magnitude (N) for a frictionless contact (end plates).
    fn normal_force(&self, k: &Kinematics) -> f64;

    /// Duration of a binary collision for effective mass `m_eff` (kg), s: the time-step
    /// check compares dt with this for the lightest pair.
    fn collision_time(&self, m_eff: f64) -> f64;

    /// Checks the law's parameters.
    fn validate(&self) -> Result<()>;
}

/// One rigid sphere's state, for evaluating a single contact outside a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Centre, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vec3,
    /// Radius, m.
    pub radius: f64,
    /// Mass, kg.
    pub mass: f64,
}

/// Forces and torques of one pair contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairForces {
    /// Force on i, N.
    pub force_i: Vec3,
    /// Force on j (= −force_i), N.
    pub force_j: Vec3,
    /// Torque on i about its centre, N m.
    pub torque_i: Vec3,
    /// Torque on j about its centre, N m.
    pub torque_j: Vec3,
    /// Overlap δ_n (≤ 0 when apart), m.
    pub overlap: f64,
}

/// Evaluates one particle–particle contact: two bodies' states in, forces and torques out.
///
/// `history` is the contact's history (default for a new contact); it is advanced by `dt`
/// (s) and reset when the bodies are apart, in which case all forces are zero. No periodic
/// image is applied.
pub fn evaluate_pair<L: ContactLaw>(law: &L, a: &Body, b: &Body, history: &mut L::History, dt: f64) -> PairForces {
    let d = a.position - b.position;
    let m_eff = a.mass * b.mass / (a.mass + b.mass);
    match pair_kernel(
        law,
        d,
        a.radius,
        b.radius,
        &a.velocity,
        &b.velocity,
        &a.angular_velocity,
        &b.angular_velocity,
        m_eff,
        history,
        dt,
    ) {
        Some((f, ti, tj, overlap)) => PairForces { force_i: f, force_j: -f, torque_i: ti, torque_j: tj, overlap },
        None => PairForces { overlap: a.radius + b.radius - d.norm(), ..Default::default() },
    }
}

/// Evaluates one particle–wall contact: the wall has infinite mass and radius and moves at
/// `wall.wall_velocity` at the contact point. Returns (force, torque) on the particle.
pub fn evaluate_wall<L: ContactLaw>(
    law: &L,
    body: &Body,
    wall: &crate::geometry::WallContact,
    history: &mut L::History,
    dt: f64,
) -> (Vec3, Vec3) {
    wall_kernel(law, wall, body.radius, &body.velocity, &body.angular_velocity, body.mass, history, dt)
}
