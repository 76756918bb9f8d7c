//! A pendular liquid bridge with a rupture distance: Willet et al. (2000)'s closed form, as
//! MercuryDPM's `LiquidBridgeWilletSpecies` writes it.
//!
//! The bridge forms when the bodies touch, pulls them together while they touch and across
//! the gap s > 0 that opens afterwards, and breaks at the rupture distance of Lian et al.
//! (1993), s_rup = (1 + θ/2) V^(1/3); it forms again only at the next touch (the hysteresis
//! [`BridgeState`] holds). With R = 2 R* (the particle radius for two equal spheres; twice
//! the particle's against a wall, where R* = r):
//!
//! * touching (s ≤ 0): F = 2π R γ cos θ;
//! * apart, bridge formed, 0 < s < s_rup: F = 2π R γ cos θ / (1 + 1.05 ŝ + 2.5 ŝ²),
//!   ŝ = s √(R / V) (Willet's Eq. 12, 1 + 2.1 Ŝ + 10 Ŝ² with his half gap Ŝ = ŝ/2);
//! * otherwise no force.
//!
//! Units: V m³, γ N/m, θ rad, s and R m, F N.

use super::Kinematics;
use super::adhesion::AdhesionModel;
use super::normal::NormalForce;
use crate::error::{Error, Result};

/// Willet's liquid bridge (F = 2π R γ cos θ touching, falling with the gap to rupture at
/// s_rup = (1 + θ/2) V^(1/3)): the parameters of MercuryDPM's
/// `LiquidBridgeWilletSpecies` (`setLiquidBridgeVolume`, `setSurfaceTension`,
/// `setContactAngle`), set by name:
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::contact::adhesion::LiquidBridge;
/// // Water (γ = 0.072 N/m, perfect wetting), 1 nl per bridge.
/// let bridge = LiquidBridge::willet().liquid_bridge_volume(1e-12).surface_tension(0.072).contact_angle(0.0);
/// assert!((bridge.rupture_distance() - 1e-4).abs() < 1e-18);
/// // Between 3 mm beads (R* = 0.75 mm) at contact: 2π (2 R*) γ cos θ.
/// let f0 = 2.0 * std::f64::consts::PI * 1.5e-3 * 0.072;
/// assert!((bridge.force(0.75e-3, 0.0) - f0).abs() < 1e-15);
/// let law = LinearSpringDashpot::table1().composed().with_adhesion(bridge);
/// assert!(law.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LiquidBridge {
    /// Liquid volume of one bridge V, m³ (> 0; MercuryDPM `liquidBridgeVolume`).
    pub liquid_bridge_volume: f64,
    /// Surface tension γ of the liquid, N/m (≥ 0; MercuryDPM `surfaceTension`).
    pub surface_tension: f64,
    /// Contact angle θ of the liquid on the solid, rad, in [0, π/2] (MercuryDPM
    /// `contactAngle`).
    pub contact_angle: f64,
}

/// Whether a contact's liquid bridge has formed (it has touched since the bridge last broke):
/// the [`LiquidBridge`] part's history. Stored in a checkpoint as 1 or 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BridgeState {
    formed: bool,
}

impl BridgeState {
    /// A contact whose bridge stands (`formed`) or not.
    pub fn new(formed: bool) -> Self {
        BridgeState { formed }
    }
    /// Whether the bridge stands.
    pub fn is_formed(&self) -> bool {
        self.formed
    }
}

impl crate::checkpoint::HistoryData for BridgeState {
    const LEN: usize = 1;
    fn store(&self, out: &mut Vec<f64>) {
        out.push(if self.formed { 1.0 } else { 0.0 });
    }
    fn load(v: &[f64]) -> Self {
        BridgeState { formed: v[0] != 0.0 }
    }
    /// The same bridge seen from the other body.
    fn reversed(&self) -> Self {
        *self
    }
}

impl LiquidBridge {
    /// A bridge whose volume and surface tension are still to be set (NaN until then, which
    /// [`AdhesionModel::validate`] refuses naming them), contact angle 0 (perfect wetting,
    /// MercuryDPM's default).
    pub fn willet() -> Self {
        LiquidBridge { liquid_bridge_volume: f64::NAN, surface_tension: f64::NAN, contact_angle: 0.0 }
    }
    /// The same bridge with liquid volume `v` (m³).
    pub fn liquid_bridge_volume(mut self, v: f64) -> Self {
        self.liquid_bridge_volume = v;
        self
    }
    /// The same bridge with surface tension `gamma` (N/m).
    pub fn surface_tension(mut self, gamma: f64) -> Self {
        self.surface_tension = gamma;
        self
    }
    /// The same bridge with contact angle `theta` (rad).
    pub fn contact_angle(mut self, theta: f64) -> Self {
        self.contact_angle = theta;
        self
    }

    /// The rupture distance s_rup = (1 + θ/2) V^(1/3), m (Lian et al.; MercuryDPM's
    /// interaction distance).
    pub fn rupture_distance(&self) -> f64 {
        (1.0 + 0.5 * self.contact_angle) * self.liquid_bridge_volume.cbrt()
    }

    /// The force of a formed bridge between bodies of effective radius `effective_radius`
    /// (R*, m; the particle's radius against a wall) at the gap `gap` (m; ≤ 0 touching), N;
    /// zero from the rupture distance on.
    #[inline(always)]
    pub fn force(&self, effective_radius: f64, gap: f64) -> f64 {
        let r = 2.0 * effective_radius;
        let f0 = 2.0 * std::f64::consts::PI * r * self.surface_tension * self.contact_angle.cos();
        if gap <= 0.0 {
            return f0;
        }
        if gap >= self.rupture_distance() {
            return 0.0;
        }
        let s = gap * (r / self.liquid_bridge_volume).sqrt();
        f0 / (1.0 + (1.05 + 2.5 * s) * s)
    }

    /// The work a formed bridge does on the bodies as they part from touching to the
    /// rupture distance, J: ∫₀^s_rup F ds = (F₀/c) (2/q) [atan((2bŝ + a)/q)]₀^ŝ_rup with
    /// a = 1.05, b = 2.5, q = √(4b − a²), c = √(R/V): the energy a loading–unloading cycle
    /// loses to the bridge (none is given back on approach, where no bridge stands).
    pub fn rupture_work(&self, effective_radius: f64) -> f64 {
        let r = 2.0 * effective_radius;
        let f0 = 2.0 * std::f64::consts::PI * r * self.surface_tension * self.contact_angle.cos();
        let c = (r / self.liquid_bridge_volume).sqrt();
        let (a, b): (f64, f64) = (1.05, 2.5);
        let q = (4.0 * b - a * a).sqrt();
        let s = self.rupture_distance() * c;
        f0 / c * (2.0 / q) * (((2.0 * b * s + a) / q).atan() - (a / q).atan())
    }
}

impl AdhesionModel for LiquidBridge {
    const ACTIVE: bool = true;
    const HAS_REACH: bool = true;
    type History = BridgeState;

    fn reach(&self) -> f64 {
        self.rupture_distance()
    }

    #[inline(always)]
    fn attraction(&self, k: &Kinematics, _: &NormalForce, history: &mut BridgeState) -> f64 {
        let gap = -k.overlap;
        if gap <= 0.0 {
            history.formed = true;
        } else if gap >= self.rupture_distance() {
            history.formed = false;
        }
        if history.formed { self.force(k.effective_radius(), gap) } else { 0.0 }
    }

    fn validate(&self) -> Result<()> {
        let v = self.liquid_bridge_volume;
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::OutOfRange {
                name: "liquid bridge volume V (m^3, MercuryDPM liquidBridgeVolume)",
                value: v,
                range: "(0, inf)",
            });
        }
        let g = self.surface_tension;
        if !(g.is_finite() && g >= 0.0) {
            return Err(Error::OutOfRange {
                name: "surface tension gamma (N/m, MercuryDPM surfaceTension)",
                value: g,
                range: "[0, inf)",
            });
        }
        let t = self.contact_angle;
        if !(0.0..=std::f64::consts::FRAC_PI_2).contains(&t) {
            return Err(Error::OutOfRange {
                name: "contact angle theta (rad, MercuryDPM contactAngle)",
                value: t,
                range: "[0, pi/2]",
            });
        }
        Ok(())
    }
}
