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
//! The paper's law is [`LinearSpringDashpot`] (Eqs. 1–2 of Third et al. 2010).

use crate::error::{Error, Result, check_finite, check_positive};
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

/// Which normal force bounds the tangential force in [`LinearSpringDashpot`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CoulombCap {
    /// The paper's Eq. 2: |F_t| ≤ μ k_n δ_n (the elastic part of the normal force).
    #[default]
    Elastic,
    /// |F_t| ≤ μ F_n with the damped normal force (what LAMMPS and LIGGGHTS do).
    TotalNormal,
}

/// The paper's linear spring–dashpot with tangential history (Third et al. 2010, Eqs. 1–2).
///
/// Normal (Eq. 1, damping-ratio form, no attraction):
///
/// F_n = max(0, k_n δ_n − c_n v_n),  c_n = 2 η_n √(m_ij k_n)
///
/// Tangential (Eq. 2): a spring **δ**_t = ∫ **v**_t dt kept per contact,
///
/// **F**_t = −(k_t **δ**_t + c_t **v**_t),  c_t = 2 η_t √(m_ij k_t),  |**F**_t| ≤ μ k_n δ_n
///
/// Each step the stored spring is first rotated into the current tangent plane (its
/// magnitude kept), then incremented by **v**_t dt. When the trial force exceeds the Coulomb
/// limit the force is scaled to the limit along the trial direction and the spring is
/// truncated to **δ**_t = −**F**_t / k_t, so that the spring alone gives the capped force
/// (Cundall–Strack). While sliding the dashpot therefore only steers the direction; it adds
/// no magnitude beyond the cap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearSpringDashpot {
    /// Normal stiffness k_n, N/m.
    pub kn: f64,
    /// Tangential stiffness k_t, N/m.
    pub kt: f64,
    /// Normal damping ratio η_n, in [0, 1).
    pub eta_n: f64,
    /// Tangential damping ratio η_t, in [0, 1).
    pub eta_t: f64,
    /// Coulomb friction coefficient μ ≥ 0.
    pub mu: f64,
    /// Which normal force bounds the friction.
    pub cap: CoulombCap,
}

impl Default for LinearSpringDashpot {
    fn default() -> Self {
        Self::table1()
    }
}

impl LinearSpringDashpot {
    /// Table 1 of the paper: k_n = 1000 N/m, k_t = 500 N/m, η_n = 0.22, η_t = 0.2, μ = 0.7,
    /// with the paper's elastic Coulomb cap.
    pub fn table1() -> Self {
        LinearSpringDashpot { kn: 1000.0, kt: 500.0, eta_n: 0.22, eta_t: 0.2, mu: 0.7, cap: CoulombCap::Elastic }
    }

    /// Restitution coefficient of a head-on collision with the max(0, ·) cutoff
    /// (independent of mass), from the closed form in `SCENE.md`.
    pub fn restitution(&self) -> f64 {
        let (_, e) = cutoff_collision(self.kn, self.eta_n, 1.0);
        e
    }

    /// Time from first touch until the normal force returns to zero, with the cutoff, for
    /// effective mass `m_eff` (kg), s.
    pub fn force_duration(&self, m_eff: f64) -> f64 {
        cutoff_collision(self.kn, self.eta_n, m_eff).0
    }
}

/// Closed form of a damped linear collision with the no-attraction cutoff: returns the time
/// until F_n = 0 and the restitution coefficient, for damping ratio 0 ≤ ζ < 1.
///
/// t_c = [π − atan2(2βω_d, ω_d² − β²)] / ω_d, e = exp(−β t_c), with β = ζω₀ and
/// ω_d = ω₀√(1 − ζ²). For ζ < 1/√2 this is `SCENE.md`'s form with `atan`; the two-argument
/// arctangent keeps it right above 1/√2, where ω_d² − β² turns negative.
pub fn cutoff_collision(kn: f64, zeta: f64, m_eff: f64) -> (f64, f64) {
    let w0 = (kn / m_eff).sqrt();
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    let beta = zeta * w0;
    let tc = (std::f64::consts::PI - (2.0 * beta * wd).atan2(wd * wd - beta * beta)) / wd;
    (tc, (-beta * tc).exp())
}

fn check_ratio(name: &'static str, v: f64) -> Result<()> {
    check_finite(name, v)?;
    if !(0.0..1.0).contains(&v) {
        return Err(Error::OutOfRange { name, value: v, range: "[0, 1)" });
    }
    Ok(())
}

/// Tangential spring: rotate into the tangent plane, keep its magnitude.
#[inline(always)]
pub fn project_spring(spring: Vec3, n: &Vec3) -> Vec3 {
    let p = spring - n * spring.dot(n);
    let p2 = p.norm_squared();
    // p2 = 0 for a fresh contact (zero spring) or a spring exactly along n: nothing is left
    // in the tangent plane.
    if p2 > 0.0 { p * (spring.norm_squared() / p2).sqrt() } else { Vec3::zeros() }
}

impl ContactLaw for LinearSpringDashpot {
    type History = Vec3;

    #[inline(always)]
    fn force(&self, k: &Kinematics, spring: &mut Vec3, dt: f64) -> Vec3 {
        let n = &k.normal;
        let sqrt_m = k.effective_mass.sqrt();
        let vn = k.velocity.dot(n);
        let vt = k.velocity - n * vn;
        let elastic = self.kn * k.overlap;
        let cn = 2.0 * self.eta_n * (self.kn).sqrt() * sqrt_m;
        let fn_mag = (elastic - cn * vn).max(0.0);

        // Tangential spring with history.
        let ct = 2.0 * self.eta_t * (self.kt).sqrt() * sqrt_m;
        let s = project_spring(*spring, n) + vt * dt;
        let trial = -(s * self.kt + vt * ct);
        let limit = self.mu
            * match self.cap {
                CoulombCap::Elastic => elastic,
                CoulombCap::TotalNormal => fn_mag,
            };
        // Coulomb cap without a data-dependent branch: scale = min(1, limit / |trial|)
        // (1 when |trial| = 0, where the quotient is infinite or NaN and `min` keeps 1).
        let t2 = trial.norm_squared();
        let sliding = t2 > limit * limit;
        let scale = (limit / t2.sqrt()).min(1.0);
        let ft = trial * scale;
        // While sliding, truncate the spring so that it alone gives the capped force.
        let truncated = ft * (-1.0 / self.kt);
        *spring = if sliding { truncated } else { s };
        n * fn_mag + ft
    }

    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        let vn = k.velocity.dot(&k.normal);
        let cn = 2.0 * self.eta_n * (self.kn * k.effective_mass).sqrt();
        (self.kn * k.overlap - cn * vn).max(0.0)
    }

    fn collision_time(&self, m_eff: f64) -> f64 {
        // The classic duration π/ω_d (the longer of the two definitions, as in the paper).
        let w0 = (self.kn / m_eff).sqrt();
        std::f64::consts::PI / (w0 * (1.0 - self.eta_n * self.eta_n).sqrt())
    }

    fn validate(&self) -> Result<()> {
        check_positive("normal stiffness k_n", self.kn)?;
        check_positive("tangential stiffness k_t", self.kt)?;
        check_ratio("normal damping ratio eta_n", self.eta_n)?;
        check_ratio("tangential damping ratio eta_t", self.eta_t)?;
        check_finite("friction coefficient mu", self.mu)?;
        if self.mu < 0.0 {
            return Err(Error::OutOfRange { name: "friction coefficient mu", value: self.mu, range: "[0, inf)" });
        }
        Ok(())
    }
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

/// Whether two spheres of radii `ri`, `rj` (m) at separation `d` (m) overlap.
#[inline(always)]
pub fn touching(d: &Vec3, ri: f64, rj: f64) -> bool {
    let sum = ri + rj;
    d.norm_squared() < sum * sum
}

/// The pair kernel shared by the simulation and [`evaluate_pair`].
///
/// `d` is the (minimum-image) separation x_i − x_j. Returns `None` (and resets the history)
/// when the spheres do not overlap; otherwise (force on i, torque on i, torque on j, overlap).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn pair_kernel<L: ContactLaw>(
    law: &L,
    d: Vec3,
    ri: f64,
    rj: f64,
    vi: &Vec3,
    vj: &Vec3,
    wi: &Vec3,
    wj: &Vec3,
    m_eff: f64,
    history: &mut L::History,
    dt: f64,
) -> Option<(Vec3, Vec3, Vec3, f64)> {
    if !touching(&d, ri, rj) {
        if *history != L::History::default() {
            *history = L::History::default();
        }
        return None;
    }
    Some(contact_kernel(law, d, ri, rj, vi, vj, wi, wj, m_eff, history, dt))
}

/// The pair kernel for spheres known to overlap ([`touching`]): (force on i, torque on i,
/// torque on j, overlap).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn contact_kernel<L: ContactLaw>(
    law: &L,
    d: Vec3,
    ri: f64,
    rj: f64,
    vi: &Vec3,
    vj: &Vec3,
    wi: &Vec3,
    wj: &Vec3,
    m_eff: f64,
    history: &mut L::History,
    dt: f64,
) -> (Vec3, Vec3, Vec3, f64) {
    let dist = d.norm_squared().sqrt();
    let overlap = (ri + rj) - dist;
    // Coincident centres have no normal; pick +x so the result stays finite (the overlap
    // check of the engine reports such a state). A cold call, so the common case is a
    // predicted branch rather than a select of both vectors.
    let n = if dist > 0.0 { d * (1.0 / dist) } else { coincident_normal() };
    let ai = ri - 0.5 * overlap;
    let aj = rj - 0.5 * overlap;
    let v = (vi - vj) - (wi * ai + wj * aj).cross(&n);
    let k = Kinematics { normal: n, overlap, velocity: v, effective_mass: m_eff };
    let f = law.force(&k, history, dt);
    let nxf = n.cross(&f);
    (f, nxf * -ai, nxf * -aj, overlap)
}

/// Contacts the engine's contact loop evaluates together ([`contact_batch`]).
pub const LANES: usize = 8;

/// One value per lane of a contact batch.
pub type Lanes = [f64; LANES];

/// A batch of [`LANES`] pair contacts, one array per component (structure of arrays), as
/// [`contact_batch`] reads them. Lanes past the used ones keep whatever they held and are
/// never passed to the law.
#[derive(Debug, Clone, Copy)]
pub struct ContactBatch {
    /// Separation x_i − x_j (minimum image), m.
    pub d: [Lanes; 3],
    /// v_i − v_j, m/s.
    pub dv: [Lanes; 3],
    /// ω_i, rad/s.
    pub wi: [Lanes; 3],
    /// ω_j, rad/s.
    pub wj: [Lanes; 3],
    /// r_i, r_j, m.
    pub r: [Lanes; 2],
    /// m_i, m_j, kg.
    pub m: [Lanes; 2],
}

impl Default for ContactBatch {
    /// Two unit spheres, apart (finite results in unused lanes).
    fn default() -> Self {
        let zero = [0.0; LANES];
        let one = [1.0; LANES];
        ContactBatch {
            d: [[3.0; LANES], zero, zero],
            dv: [zero; 3],
            wi: [zero; 3],
            wj: [zero; 3],
            r: [one; 2],
            m: [one; 2],
        }
    }
}

/// Results of [`contact_batch`], one array per component.
#[derive(Debug, Clone, Copy, Default)]
pub struct BatchForces {
    /// Force on i, N.
    pub force: [Lanes; 3],
    /// Torque on i, N m.
    pub torque_i: [Lanes; 3],
    /// Torque on j, N m.
    pub torque_j: [Lanes; 3],
    /// Overlap δ_n, m.
    pub overlap: Lanes,
}

/// [`contact_kernel`] for the contacts in lanes `0..used` (all known to overlap), lane by
/// lane with the same arithmetic (so bitwise the same results). A full batch
/// (`used == LANES`) is written so that the compiler evaluates the lanes side by side in
/// vector registers; a partial one runs lane by lane. The law sees only the used lanes.
///
/// A build for a CPU without AVX2 (the default x86-64 target, as crates that depend on
/// drumdem build it) runs an AVX2 copy of the batch when the CPU has AVX2, chosen at run
/// time; the results are bitwise the same (no fused multiply-add either way).
#[inline(always)]
pub fn contact_batch<L: ContactLaw>(
    law: &L,
    c: &ContactBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    out: &mut BatchForces,
    used: usize,
) {
    if used < LANES {
        for (l, h) in history.iter_mut().enumerate().take(used) {
            contact_lane(law, c, l, h, dt, out);
        }
        return;
    }
    #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        unsafe { contact_batch_avx2(law, c, history, dt, out) };
        return;
    }
    contact_batch_lanes(law, c, history, dt, out)
}

/// [`contact_batch_lanes`] compiled for AVX2.
#[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
#[target_feature(enable = "avx2")]
fn contact_batch_avx2<L: ContactLaw>(
    law: &L,
    c: &ContactBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    out: &mut BatchForces,
) {
    contact_batch_lanes(law, c, history, dt, out)
}

#[inline(always)]
fn contact_batch_lanes<L: ContactLaw>(
    law: &L,
    c: &ContactBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    out: &mut BatchForces,
) {
    for (l, h) in history.iter_mut().enumerate() {
        contact_lane(law, c, l, h, dt, out);
    }
}

/// One lane of [`contact_batch`]: [`contact_kernel`]'s arithmetic, repeated (calling it
/// measured 1.5–2.5 % slower on the native build); a test holds the two equal bit for bit.
#[inline(always)]
fn contact_lane<L: ContactLaw>(
    law: &L,
    c: &ContactBatch,
    l: usize,
    history: &mut L::History,
    dt: f64,
    out: &mut BatchForces,
) {
    let d = Vec3::new(c.d[0][l], c.d[1][l], c.d[2][l]);
    let (ri, rj) = (c.r[0][l], c.r[1][l]);
    let (mi, mj) = (c.m[0][l], c.m[1][l]);
    let dist = d.norm_squared().sqrt();
    let overlap = (ri + rj) - dist;
    let n = if dist > 0.0 { d * (1.0 / dist) } else { Vec3::x() };
    let ai = ri - 0.5 * overlap;
    let aj = rj - 0.5 * overlap;
    let wi = Vec3::new(c.wi[0][l], c.wi[1][l], c.wi[2][l]);
    let wj = Vec3::new(c.wj[0][l], c.wj[1][l], c.wj[2][l]);
    let dv = Vec3::new(c.dv[0][l], c.dv[1][l], c.dv[2][l]);
    let v = dv - (wi * ai + wj * aj).cross(&n);
    let k = Kinematics { normal: n, overlap, velocity: v, effective_mass: mi * mj / (mi + mj) };
    let f = law.force(&k, history, dt);
    let nxf = n.cross(&f);
    let (ti, tj) = (nxf * -ai, nxf * -aj);
    for a in 0..3 {
        out.force[a][l] = f[a];
        out.torque_i[a][l] = ti[a];
        out.torque_j[a][l] = tj[a];
    }
    out.overlap[l] = overlap;
}

/// A batch of [`LANES`] frictional wall contacts (one per particle), one array per
/// component, as [`wall_batch`] reads them. Lanes past the used ones keep whatever they held
/// and are never passed to the law.
#[derive(Debug, Clone, Copy)]
pub struct WallBatch {
    /// Unit normal from the wall into the particle.
    pub normal: [Lanes; 3],
    /// Overlap δ > 0, m.
    pub overlap: Lanes,
    /// Velocity of the wall material at the contact point, m/s.
    pub wall_velocity: [Lanes; 3],
    /// Particle velocity, m/s.
    pub v: [Lanes; 3],
    /// Particle angular velocity, rad/s.
    pub w: [Lanes; 3],
    /// Particle radius, m.
    pub r: Lanes,
    /// Particle mass, kg.
    pub m: Lanes,
}

impl Default for WallBatch {
    /// A unit sphere barely touching a still wall (finite results in unused lanes).
    fn default() -> Self {
        let zero = [0.0; LANES];
        WallBatch {
            normal: [[1.0; LANES], zero, zero],
            overlap: [1e-3; LANES],
            wall_velocity: [zero; 3],
            v: [zero; 3],
            w: [zero; 3],
            r: [1.0; LANES],
            m: [1.0; LANES],
        }
    }
}

/// [`wall_kernel`] for the frictional contacts in lanes `0..used`, lane by lane with the same
/// arithmetic (bitwise the same results): force and torque on each particle. As in
/// [`contact_batch`], only a full batch is vectorised and the law sees only the used lanes.
/// Chosen at run time like [`contact_batch`].
#[inline(always)]
pub fn wall_batch<L: ContactLaw>(
    law: &L,
    c: &WallBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    force: &mut [Lanes; 3],
    torque: &mut [Lanes; 3],
    used: usize,
) {
    if used < LANES {
        for (l, h) in history.iter_mut().enumerate().take(used) {
            wall_lane(law, c, l, h, dt, force, torque);
        }
        return;
    }
    #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        unsafe { wall_batch_avx2(law, c, history, dt, force, torque) };
        return;
    }
    wall_batch_lanes(law, c, history, dt, force, torque)
}

/// [`wall_batch_lanes`] compiled for AVX2.
#[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
#[target_feature(enable = "avx2")]
fn wall_batch_avx2<L: ContactLaw>(
    law: &L,
    c: &WallBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    force: &mut [Lanes; 3],
    torque: &mut [Lanes; 3],
) {
    wall_batch_lanes(law, c, history, dt, force, torque)
}

#[inline(always)]
fn wall_batch_lanes<L: ContactLaw>(
    law: &L,
    c: &WallBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    force: &mut [Lanes; 3],
    torque: &mut [Lanes; 3],
) {
    for (l, h) in history.iter_mut().enumerate() {
        wall_lane(law, c, l, h, dt, force, torque);
    }
}

/// One lane of [`wall_batch`]: [`wall_kernel`]'s frictional case, repeated like
/// [`contact_lane`]; the same test holds the two equal bit for bit.
#[inline(always)]
fn wall_lane<L: ContactLaw>(
    law: &L,
    c: &WallBatch,
    l: usize,
    history: &mut L::History,
    dt: f64,
    force: &mut [Lanes; 3],
    torque: &mut [Lanes; 3],
) {
    let n = Vec3::new(c.normal[0][l], c.normal[1][l], c.normal[2][l]);
    let v = Vec3::new(c.v[0][l], c.v[1][l], c.v[2][l]);
    let w = Vec3::new(c.w[0][l], c.w[1][l], c.w[2][l]);
    let wv = Vec3::new(c.wall_velocity[0][l], c.wall_velocity[1][l], c.wall_velocity[2][l]);
    let a = c.r[l] - 0.5 * c.overlap[l];
    let vrel = (v - wv) - (w * a).cross(&n);
    let k = Kinematics { normal: n, overlap: c.overlap[l], velocity: vrel, effective_mass: c.m[l] };
    let f = law.force(&k, history, dt);
    let t = n.cross(&f) * -a;
    for d in 0..3 {
        force[d][l] = f[d];
        torque[d][l] = t[d];
    }
}

/// The normal used for coincident centres.
#[cold]
#[inline(never)]
fn coincident_normal() -> Vec3 {
    Vec3::x()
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

/// The wall kernel shared by the simulation and [`evaluate_wall`]: a particle against a wall
/// of infinite mass and radius. Returns (force, torque) on the particle.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn wall_kernel<L: ContactLaw>(
    law: &L,
    wall: &crate::geometry::WallContact,
    r: f64,
    v: &Vec3,
    w: &Vec3,
    mass: f64,
    history: &mut L::History,
    dt: f64,
) -> (Vec3, Vec3) {
    let n = wall.normal;
    let a = r - 0.5 * wall.overlap;
    let vrel = (v - wall.wall_velocity) - (w * a).cross(&n);
    let k = Kinematics { normal: n, overlap: wall.overlap, velocity: vrel, effective_mass: mass };
    if wall.frictional {
        let f = law.force(&k, history, dt);
        (f, n.cross(&f) * -a)
    } else {
        (n * law.normal_force(&k), Vec3::zeros())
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

/// The touching test over a run of listed pairs (the engine's first pass over a block).
///
/// Pair `q` of the run is (`first[q]`, `second[q]`), global particle indices; `x` and `r`
/// hold the positions (m) and radii (m) of the block's particles, global indices
/// `lo..lo + x.len()`. Every first particle lies in the block and every second one at or
/// after its start (in a neighbour list, first < second). A pair whose second particle lies
/// past the block (a cross-block pair, its force computed elsewhere) always passes;
/// `may_cross = false` promises there are none (a cheaper loop where the test runs pair by
/// pair). Writes `q0 + q` for every pair that passes to `out[kept..]`, in ascending order,
/// and returns the new `kept`. Positions past the returned count may be overwritten.
///
/// Two spheres touch when |min_image(x_i − x_j)|² < (r_i + r_j)², as [`touching`] tests.
/// With a geometry whose [`Geometry::min_image_kind`](crate::geometry::Geometry::min_image_kind)
/// is the identity or a finite positive axial period, on a CPU with AVX-512F, the test runs
/// 16 pairs at a time with gathers and a compress (chosen at run time, bitwise the same
/// decisions); otherwise pair by pair, without branches.
///
/// Panics if a first particle lies outside the block, a second one before it (or, with
/// `may_cross = false`, after it), if `r` and `x` or `first` and `second` differ in length,
/// or if `out` has fewer than `kept + first.len()` values.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn touching_pairs<G: crate::geometry::Geometry>(
    geometry: &G,
    first: &[u32],
    second: &[u32],
    lo: usize,
    x: &[Vec3],
    r: &[f64],
    may_cross: bool,
    q0: usize,
    out: &mut [u32],
    kept: usize,
) -> usize {
    let n_b = x.len();
    assert!(r.len() == n_b && first.len() == second.len(), "one radius per particle, one second per first");
    assert!(kept <= out.len() && first.len() <= out.len() - kept, "room for every pair");
    #[cfg(target_arch = "x86_64")]
    {
        use crate::geometry::MinImage;
        let image = geometry.min_image_kind();
        let known = match image {
            MinImage::Identity => true,
            MinImage::AxialPeriod(l) => l > 0.0 && l.is_finite(),
            MinImage::Custom => false,
        };
        // Indices, and three times the block length, fit the 32-bit lanes.
        let fits = lo.checked_add(n_b).is_some_and(|e| e <= i32::MAX as usize)
            && n_b <= (i32::MAX as usize - 2) / 3
            && q0.checked_add(first.len()).is_some_and(|e| e <= u32::MAX as usize);
        let avx512 = cfg!(target_feature = "avx512f") || std::arch::is_x86_feature_detected!("avx512f");
        if known && fits && avx512 {
            // SAFETY: the CPU supports AVX-512F, and the lengths and index ranges are as the
            // kernel requires (all checked above); the kernel checks every index before it
            // gathers.
            return unsafe { touching_pairs_avx512(geometry, image, first, second, lo, x, r, q0, out, kept) };
        }
    }
    if may_cross {
        touching_pairs_scalar::<G, true>(geometry, first, second, lo, x, r, q0, out, kept)
    } else {
        touching_pairs_scalar::<G, false>(geometry, first, second, lo, x, r, q0, out, kept)
    }
}

/// [`touching_pairs`], pair by pair; `CROSS` allows cross-block pairs.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn touching_pairs_scalar<G: crate::geometry::Geometry, const CROSS: bool>(
    geometry: &G,
    first: &[u32],
    second: &[u32],
    lo: usize,
    x: &[Vec3],
    r: &[f64],
    q0: usize,
    out: &mut [u32],
    mut kept: usize,
) -> usize {
    let n_b = x.len();
    let out = &mut out[..kept + first.len()];
    for (q, (&i, &j)) in first.iter().zip(second).enumerate() {
        // A first particle outside the block fails the bounds check of x[il]; a second one
        // before the block wraps to a large index, which fails it too (without cross pairs)
        // or is caught here.
        let (il, jl) = ((i as usize).wrapping_sub(lo), (j as usize).wrapping_sub(lo));
        let cross = CROSS && jl >= n_b;
        if cross {
            assert!(j as usize >= lo, "second particle of a pair before the block");
        }
        let jj = if cross { il } else { jl };
        let d = geometry.min_image(x[il] - x[jj]);
        let keep = touching(&d, r[il], r[jj]) | cross;
        // Write unconditionally, advance only when kept.
        out[kept] = (q0 + q) as u32;
        kept += usize::from(keep);
    }
    kept
}

/// [`touching_pairs`] for AVX-512F: 16 pairs per iteration, the rest pair by pair.
///
/// # Safety
/// The CPU must support AVX-512F; `r.len() == x.len()`, `first.len() == second.len()`,
/// `kept + first.len() <= out.len()`, `lo + x.len() <= i32::MAX`,
/// `3 x.len() + 2 <= i32::MAX` and `q0 + first.len() <= u32::MAX`; `image` must be
/// `geometry`'s [`crate::geometry::Geometry::min_image_kind`], an axial period finite and
/// positive.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[allow(clippy::too_many_arguments)]
unsafe fn touching_pairs_avx512<G: crate::geometry::Geometry>(
    geometry: &G,
    image: crate::geometry::MinImage,
    first: &[u32],
    second: &[u32],
    lo: usize,
    x: &[Vec3],
    r: &[f64],
    q0: usize,
    out: &mut [u32],
    mut kept: usize,
) -> usize {
    use std::arch::x86_64::*;
    let n_b = x.len();
    let m = first.len();
    let kept_at_entry = kept;
    let (period, periodic) = match image {
        crate::geometry::MinImage::AxialPeriod(l) => (l, true),
        _ => (0.0, false),
    };
    let xp = x.as_ptr() as *const f64;
    let rp = r.as_ptr();
    let lo_v = _mm512_set1_epi32(lo as i32);
    let nb_v = _mm512_set1_epi32(n_b as i32);
    let iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    let (l_v, half_v, neg_half_v) =
        (_mm512_set1_pd(period), _mm512_set1_pd(0.5 * period), _mm512_set1_pd(-0.5 * period));
    let mut q = 0;
    while q + 16 <= m {
        // SAFETY: q + 16 <= m = first.len() = second.len().
        let (fi, se) = unsafe {
            (
                _mm512_loadu_si512(first.as_ptr().add(q) as *const __m512i),
                _mm512_loadu_si512(second.as_ptr().add(q) as *const __m512i),
            )
        };
        // Unsigned: an index below `lo` wraps to a large value.
        let il = _mm512_sub_epi32(fi, lo_v);
        let jl = _mm512_sub_epi32(se, lo_v);
        assert!(_mm512_cmpge_epu32_mask(il, nb_v) == 0, "first particle of a pair outside the block");
        assert!(_mm512_cmplt_epu32_mask(se, lo_v) == 0, "second particle of a pair before the block");
        let cross = _mm512_cmpge_epu32_mask(jl, nb_v);
        let jj = _mm512_mask_blend_epi32(cross, jl, il);
        // 3 i fits an i32 lane: i < n_b <= (i32::MAX - 2) / 3.
        let i3 = _mm512_add_epi32(il, _mm512_add_epi32(il, il));
        let j3 = _mm512_add_epi32(jj, _mm512_add_epi32(jj, jj));
        let mut touch: u16 = 0;
        for h in 0..2 {
            let (ii, ij, ri, rj) = if h == 0 {
                (
                    _mm512_castsi512_si256(i3),
                    _mm512_castsi512_si256(j3),
                    _mm512_castsi512_si256(il),
                    _mm512_castsi512_si256(jj),
                )
            } else {
                (
                    _mm512_extracti64x4_epi64::<1>(i3),
                    _mm512_extracti64x4_epi64::<1>(j3),
                    _mm512_extracti64x4_epi64::<1>(il),
                    _mm512_extracti64x4_epi64::<1>(jj),
                )
            };
            // SAFETY: every index is below n_b (checked above; cross pairs use i twice),
            // so 3 i + 2 < 3 n_b = the f64s of `x`, and i < n_b = `r.len()`.
            let (dx, dy, mut dz, sum) = unsafe {
                let dx = _mm512_sub_pd(_mm512_i32gather_pd::<8>(ii, xp), _mm512_i32gather_pd::<8>(ij, xp));
                let dy =
                    _mm512_sub_pd(_mm512_i32gather_pd::<8>(ii, xp.add(1)), _mm512_i32gather_pd::<8>(ij, xp.add(1)));
                let dz =
                    _mm512_sub_pd(_mm512_i32gather_pd::<8>(ii, xp.add(2)), _mm512_i32gather_pd::<8>(ij, xp.add(2)));
                let sum = _mm512_add_pd(_mm512_i32gather_pd::<8>(ri, rp), _mm512_i32gather_pd::<8>(rj, rp));
                (dx, dy, dz, sum)
            };
            if periodic {
                // As `Drum::min_image`: d.z − L above L/2, else d.z + L below −L/2 (for
                // L > 0 at most one of the two holds).
                let above = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(dz, half_v);
                let below = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(dz, neg_half_v);
                dz = _mm512_mask_sub_pd(dz, above, dz, l_v);
                dz = _mm512_mask_add_pd(dz, below, dz, l_v);
            }
            // |d|² as nalgebra sums it: (x² + y²) + z²; `<` is false for NaN, as in Rust.
            let d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
            let t = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(d2, _mm512_mul_pd(sum, sum));
            touch |= (t as u16) << (8 * h);
        }
        let keep = touch | cross;
        // q0 + q + 15 <= u32::MAX: the 32-bit lanes wrap to the same bits.
        let qv = _mm512_add_epi32(iota, _mm512_set1_epi32((q0 + q) as i32));
        // SAFETY: at most one value is kept per pair, so kept <= kept_at_entry + q, and the
        // 16 values land in out[kept..kept + 16], inside out[..kept_at_entry + m].
        debug_assert!(kept + 16 <= kept_at_entry + m);
        unsafe {
            _mm512_storeu_si512(out.as_mut_ptr().add(kept) as *mut __m512i, _mm512_maskz_compress_epi32(keep, qv))
        };
        kept += keep.count_ones() as usize;
        q += 16;
    }
    // The rest, pair by pair (kept <= kept_at_entry + q, so out has room for them).
    touching_pairs_scalar::<G, true>(geometry, &first[q..], &second[q..], lo, x, r, q0 + q, out, kept)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_matches_scene_numbers() {
        let law = LinearSpringDashpot::table1();
        let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.0015f64.powi(3);
        assert!((m - 3.5343e-5).abs() < 1e-9);
        assert!((law.restitution() - 0.54419).abs() < 2e-5);
        assert!((law.force_duration(m / 2.0) - 3.677e-4).abs() < 1e-7);
        assert!((law.force_duration(m) - 5.200e-4).abs() < 1e-7);
        assert!((law.collision_time(m / 2.0) - 4.281e-4).abs() < 1e-7);
    }
}
