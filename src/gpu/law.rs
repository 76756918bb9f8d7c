//! The laws the GPU kernels evaluate, as the parameters of the kernels' uniform block.
//!
//! A law the device can evaluate is a normal part ([`LinearNormal`] or [`HertzNormal`]) with
//! the one history spring ([`ConstantStiffness`] or [`MindlinStiffness`]), every Coulomb form
//! and both spring updates, without rolling resistance or adhesion: the paper's
//! [`LinearSpringDashpot`], [`HertzMindlin`] and their compositions. The constant factors are
//! formed here by the expressions the CPU evaluates, left to right, so that the shader's
//! products are the CPU's bit for bit.

use crate::contact::adhesion::NoAdhesion;
use crate::contact::normal::{HertzNormal, LinearNormal, NormalModel};
use crate::contact::tangential::{ConstantStiffness, CoulombForm, HistorySpring, MindlinStiffness, SpringStiffness};
use crate::contact::{Contact, ContactLaw, HertzMindlin, LinearSpringDashpot, NoRolling, PairTable, TangentialUpdate};
use crate::math::Vec3;

mod sealed {
    pub trait Sealed {}
}

/// A contact law the GPU kernels evaluate: [`LinearSpringDashpot`], [`HertzMindlin`] and
/// the compositions [`Contact`] of [`LinearNormal`] or [`HertzNormal`] with
/// [`ConstantStiffness`] or [`MindlinStiffness`] without rolling or adhesion (every Coulomb
/// form, both spring updates). Sealed, so the set grows with the kernels.
pub trait GpuLaw: ContactLaw + sealed::Sealed {
    /// The kernels' parameters of this law.
    #[doc(hidden)]
    fn params(&self) -> LawParams;
    /// The tangential spring (m) of a history.
    fn spring(history: &Self::History) -> Vec3;
    /// The history whose tangential spring is `spring` (m).
    fn with_spring(spring: Vec3) -> Self::History;
    /// The table the drum kernels index by species: its side and its entries, row-major (one
    /// law: side 1).
    #[doc(hidden)]
    fn table(&self) -> (u32, Vec<LawParams>) {
        (1, vec![self.params()])
    }
}

/// The law's block of the shaders' uniform buffer (`struct Law` of `shaders/law.wgsl`).
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawParams {
    pub(crate) n: [f64; 3],
    pub(crate) t: [f64; 2],
    pub(crate) mu: f64,
    pub(crate) normal: u32,
    pub(crate) stiffness: u32,
    pub(crate) form: u32,
    pub(crate) flags: u32,
}

/// The size of `struct Law` in the shader, bytes: 8 f64, 5 u32, padded to 8.
pub(crate) const LAW_BYTES: usize = 88;

impl LawParams {
    /// The uniform block for `count` contacts advanced by `dt` (s), as the shader lays it out.
    pub(crate) fn bytes(&self, dt: f64, count: u32) -> [u8; LAW_BYTES] {
        let mut out = [0u8; LAW_BYTES];
        // The last: 1 / r of a wall (its radius is infinite), as the CPU's R* has it.
        let floats = [self.n[0], self.n[1], self.n[2], self.t[0], self.t[1], self.mu, dt, 1.0 / f64::INFINITY];
        for (k, x) in floats.iter().enumerate() {
            out[8 * k..8 * k + 8].copy_from_slice(&x.to_le_bytes());
        }
        for (k, x) in [self.normal, self.stiffness, self.form, self.flags, count].iter().enumerate() {
            out[64 + 4 * k..68 + 4 * k].copy_from_slice(&x.to_le_bytes());
        }
        out
    }
}

/// A normal part the kernels know: its selector and three factors.
trait GpuNormal: NormalModel {
    fn factors(&self) -> (u32, [f64; 3]);
}

impl GpuNormal for LinearNormal {
    /// k_n; 2 η_n √k_n, the dashpot's factor of √m*; 2 η_n, the frictionless force's factor
    /// of √(k_n m*) (the CPU's two expressions, `normal.rs`).
    fn factors(&self) -> (u32, [f64; 3]) {
        (0, [self.kn, 2.0 * self.eta_n * (self.kn).sqrt(), 2.0 * self.eta_n])
    }
}

impl GpuNormal for HertzNormal {
    /// 4/3 E*, the damping factor, 2 E*.
    fn factors(&self) -> (u32, [f64; 3]) {
        (1, [4.0 / 3.0 * self.e_star, self.damping, 2.0 * self.e_star])
    }
}

/// A spring stiffness the kernels know: its selector and two factors.
trait GpuStiffness: SpringStiffness {
    fn factors(&self) -> (u32, [f64; 2]);
}

impl GpuStiffness for ConstantStiffness {
    /// k_t; 2 η_t √k_t, the dashpot's factor of √m*.
    fn factors(&self) -> (u32, [f64; 2]) {
        (0, [self.kt, 2.0 * self.eta_t * (self.kt).sqrt()])
    }
}

impl GpuStiffness for MindlinStiffness {
    /// 8 G*, the damping factor.
    fn factors(&self) -> (u32, [f64; 2]) {
        (1, [8.0 * self.g_star, self.damping])
    }
}

fn params_of<N: GpuNormal, S: GpuStiffness>(normal: &N, spring: &HistorySpring<S>) -> LawParams {
    let (normal_kind, n) = normal.factors();
    let (stiffness, t) = spring.stiffness.factors();
    let form = match spring.form {
        CoulombForm::TruncateSpring => 0,
        CoulombForm::OnCone => 1,
        CoulombForm::SpringOnly => 2,
    };
    let midpoint = spring.update == TangentialUpdate::Midpoint;
    LawParams {
        n,
        t,
        mu: spring.mu,
        normal: normal_kind,
        stiffness,
        form,
        flags: u32::from(spring.elastic_bound) | (u32::from(midpoint) << 1),
    }
}

impl sealed::Sealed for LinearSpringDashpot {}
impl GpuLaw for LinearSpringDashpot {
    fn params(&self) -> LawParams {
        params_of(&self.normal(), &self.spring())
    }
    fn spring(history: &Vec3) -> Vec3 {
        *history
    }
    fn with_spring(spring: Vec3) -> Vec3 {
        spring
    }
}

impl sealed::Sealed for HertzMindlin {}
impl GpuLaw for HertzMindlin {
    fn params(&self) -> LawParams {
        params_of(&self.normal_part(), &self.spring())
    }
    fn spring(history: &Vec3) -> Vec3 {
        *history
    }
    fn with_spring(spring: Vec3) -> Vec3 {
        spring
    }
}

impl<L: GpuLaw> sealed::Sealed for PairTable<L> {}
/// A law per species pair: on the device, in the drum's kernels ([`GpuDevice::drum_forces`](super::GpuDevice::drum_forces),
/// [`GpuDevice::run_steps`](super::GpuDevice::run_steps)); the single-contact kernels refuse it.
impl<L: GpuLaw> GpuLaw for PairTable<L> {
    fn params(&self) -> LawParams {
        self.entries()[0].params()
    }
    fn spring(history: &Self::History) -> Vec3 {
        L::spring(history)
    }
    fn with_spring(spring: Vec3) -> Self::History {
        L::with_spring(spring)
    }
    /// (n + 1)² entries for n species, the walls' row and column last; one entry for a table
    /// refused for its size (`PairTable::index`'s clamp).
    fn table(&self) -> (u32, Vec<LawParams>) {
        let entries = self.entries();
        let side = if entries.len() == 1 { 1 } else { self.covered() + 1 };
        (side as u32, entries.iter().map(GpuLaw::params).collect())
    }
}

#[allow(private_bounds)]
impl<N: GpuNormal, S: GpuStiffness> sealed::Sealed for Contact<N, S, NoRolling, NoAdhesion> {}
#[allow(private_bounds)]
impl<N: GpuNormal, S: GpuStiffness> GpuLaw for Contact<N, S, NoRolling, NoAdhesion> {
    fn params(&self) -> LawParams {
        params_of(&self.normal, &self.tangential)
    }
    fn spring(history: &Self::History) -> Vec3 {
        history.0
    }
    fn with_spring(spring: Vec3) -> Self::History {
        (spring, (), ())
    }
}
