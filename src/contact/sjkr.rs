//! LIGGGHTS' simplified JKR cohesion (`cohesion sjkr`): an attraction proportional to the
//! area of the contact circle, F = k_c A, acting only while the bodies touch.
//!
//! A is the area of the circle where the two spheres' surfaces cross (LIGGGHTS writes it
//! with the centre distance d: A = −π/4 (d − r_i − r_j)(d + r_i − r_j)(d − r_i + r_j)(d +
//! r_i + r_j)/d², positive for an overlap). With d = r_i + r_j − δ this is
//! A = π δ (2 r_i − δ)(2 r_j − δ)(2 (r_i + r_j) − δ) / (4 d²), the form computed here (the
//! first factor is δ itself rather than the difference of two nearly equal lengths); a
//! sphere against a wall (r_j = ∞) gives its limit, the cap circle A = π (2 r δ − δ²).

use super::Kinematics;
use super::adhesion::AdhesionModel;
use super::normal::NormalForce;
use crate::error::{Error, Result};

/// LIGGGHTS' `cohesion sjkr`: F = k_c A while touching, A the contact circle's area.
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::contact::adhesion::Sjkr;
/// // Two 3 mm glass beads, overlap 1 µm: A = π (r δ − δ²/4).
/// let k = Kinematics::new(vec3(1.0, 0.0, 0.0), 1e-6, Vec3::zeros(), 1.8e-5).with_radii(1.5e-3, 1.5e-3);
/// let a = std::f64::consts::PI * (1.5e-3 * 1e-6 - 0.25e-12);
/// assert!((Sjkr::contact_area(&k) - a).abs() < 1e-12 * a);
/// let law = LinearSpringDashpot::table1().composed().with_adhesion(Sjkr::new(3e5));
/// assert!(law.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Sjkr {
    /// The cohesion energy density k_c, J/m³ (= N/m², ≥ 0): LIGGGHTS'
    /// `cohesionEnergyDensity` (a `peratomtypepair` property there, one value per type
    /// pair; here one per law, a [`PairTable`](super::PairTable) gives one per pair).
    pub cohesion_energy_density: f64,
}

impl Sjkr {
    /// The part with cohesion energy density `cohesion_energy_density` (k_c, J/m³).
    pub fn new(cohesion_energy_density: f64) -> Self {
        Sjkr { cohesion_energy_density }
    }

    /// The area of the contact circle of `k` (m²; zero when not touching): from its overlap
    /// and both radii ([`Kinematics::radii`]; `f64::INFINITY` for a wall).
    #[inline(always)]
    pub fn contact_area(k: &Kinematics) -> f64 {
        let delta = k.overlap;
        if delta <= 0.0 {
            return 0.0;
        }
        let [ri, rj] = k.radii;
        let area = if rj.is_infinite() {
            std::f64::consts::PI * (2.0 * ri * delta - delta * delta)
        } else {
            let d = ri + rj - delta;
            std::f64::consts::PI * delta * (2.0 * ri - delta) * (2.0 * rj - delta) * (2.0 * (ri + rj) - delta)
                / (4.0 * d * d)
        };
        // Past the smaller sphere's diameter the formula turns negative (the overlap guard
        // stops a run long before).
        area.max(0.0)
    }
}

impl AdhesionModel for Sjkr {
    const ACTIVE: bool = true;
    type History = ();

    #[inline(always)]
    fn attraction(&self, k: &Kinematics, _: &NormalForce, _: &mut ()) -> f64 {
        self.cohesion_energy_density * Self::contact_area(k)
    }

    fn validate(&self) -> Result<()> {
        let kc = self.cohesion_energy_density;
        if !(kc.is_finite() && kc >= 0.0) {
            return Err(Error::OutOfRange {
                name: "cohesion energy density k_c (J/m^3, LIGGGHTS cohesionEnergyDensity)",
                value: kc,
                range: "[0, inf)",
            });
        }
        Ok(())
    }
}
