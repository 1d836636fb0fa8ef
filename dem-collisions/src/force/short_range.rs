//! The seed's short-range repulsion (Glowinski, Pan, Hesla & Joseph 1999, Int. J. Multiphase
//! Flow 25; Glowinski, Pan, Hesla, Joseph & Périaux 2001, J. Comput. Phys. 169, §"collision
//! model"; used with ρ = h_Ω, ε_p = ε_w = 5×10⁻⁷ (cgs) by Pan, Joseph, Bai, Glowinski & Sarin
//! 2002, J. Fluid Mech. 451):
//! ```text
//! F_ij = 0                                              if d_ij > R_i + R_j + ρ
//! F_ij = (1/ε_p) ((R_i + R_j + ρ − d_ij)/ρ)² (G_i − G_j)/d_ij   otherwise
//! ```
//! and for a wall, the particle against its mirror image P'_i (centre G'_i reflected in the
//! wall, same radius, d'_i = |G_i − G'_i| = twice the distance to the wall):
//! ```text
//! F_i^W = (1/ε_w) ((2R_i + ρ − d'_i)/ρ)² (G_i − G'_i)/d'_i      if d'_i ≤ 2R_i + ρ
//! ```
//! so the wall zone is ρ/2 wide in gap. [`ShortRangeWall::Distance`] instead uses the distance
//! to the wall with R_j = 0, `((R_i + ρ − d)/ρ)²`, a zone ρ wide (the reading in some later
//! papers).
//!
//! Units. The bracket is dimensionless, so as written 1/ε is a force (dyn in cgs): that is
//! [`ShortRangeUnits::Force`], the default. Some later papers (e.g. Wan & Turek 2006) read the
//! same expression as a force per unit mass; [`ShortRangeUnits::PerUnitMass`] multiplies by
//! the pair mass 2m* (= m for equal particles, m_i for a wall) so that Newton's third law
//! still holds. With the seed's numbers both keep the pile out of contact (see the tests): for
//! d = 0.635 cm nylon spheres, 1/ε = 2×10⁶ dyn against a weight of 150 dyn.
//!
//! The repulsion has no tangential part, and as in the papers no damping by default. The
//! optional `damping` ζ (a damping ratio, scene key `collisions.damping`) adds a normal dashpot
//! inside the zone, `F = max(0, (1/ε)(…)² − c v_n)` with `c = 2ζ√(k m*)` and k the law's local
//! stiffness |dF/d(gap)| (so c vanishes at the zone's edge, where the force does): without it a
//! particle held in two overlapping zones (the S1 slot: both side walls' zones cover the
//! 0.025 cm clearances) rings at ~2×10⁴ rad/s, a period below a fluid step, and the
//! hydrodynamic force, held constant over each fluid step, can feed that ringing instead of
//! damping it (docs/seed-fluidization-1204.md, "Slot ringing").
//!
//! Source note: the full texts of the three papers were not available when this was written;
//! the expressions above are the ones quoted in the project's issue and in secondary sources
//! that reproduce Glowinski's model (e.g. the Feel++ "swimmer" documentation of the
//! repulsion force, and public implementations that treat the wall as a mirror particle), and
//! the unit reading rests on the dimensional argument above. Both readings are selectable so a
//! scene can follow whichever paper it reproduces.
//!
//! Time step: for S1 (m* = 0.077 g, ρ = 0.06858 cm, ε = 5×10⁻⁷, approach at 10 cm/s)
//! [`ShortRangeParams::contact_time`] gives about 0.8 ms, so DEM steps of 2–4×10⁻⁵ s, i.e.
//! 25–50 sub-steps per fluid step of 10⁻³ s.

use super::{Contact, ForceLaw};
use crate::dim::Dim;
use crate::error::ConfigError;
use serde::{Deserialize, Serialize};

/// What 1/ε multiplies.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShortRangeUnits {
    /// (1/ε)(…)² is a force (Glowinski et al. 2001 as written).
    #[default]
    Force,
    /// (1/ε)(…)² is a force per unit mass; multiplied by the pair mass 2m* (wall: m_i).
    PerUnitMass,
}

/// How the wall force measures distance.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShortRangeWall {
    /// Mirror-image particle (Glowinski et al. 1999/2001): zone ρ/2 wide in gap.
    #[default]
    Image,
    /// Distance to the wall with R_j = 0: zone ρ wide in gap.
    Distance,
}

/// Validated short-range repulsion parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct ShortRangeParams {
    /// Security zone ρ (length).
    pub security_zone: f64,
    /// Particle–particle stiffness parameter ε_p.
    pub stiffness: f64,
    /// Particle–wall stiffness parameter ε_w.
    pub wall_stiffness: f64,
    /// Meaning of 1/ε.
    pub units: ShortRangeUnits,
    /// Wall distance convention.
    pub wall: ShortRangeWall,
    /// Damping ratio ζ of the normal dashpot inside the zone; 0 (the papers' law) by default.
    pub damping: f64,
}

impl ShortRangeParams {
    /// Validate. `key` prefixes error keys.
    pub fn new(
        security_zone: f64,
        stiffness: f64,
        wall_stiffness: f64,
        units: ShortRangeUnits,
        wall: ShortRangeWall,
        key: &str,
    ) -> Result<Self, ConfigError> {
        if !(security_zone.is_finite() && security_zone > 0.0) {
            return Err(ConfigError::new(
                format!("{key}.security_zone"),
                format!("must be > 0, got {security_zone}"),
            ));
        }
        if !(stiffness.is_finite() && stiffness > 0.0) {
            return Err(ConfigError::new(
                format!("{key}.stiffness"),
                format!("must be > 0, got {stiffness}"),
            ));
        }
        if !(wall_stiffness.is_finite() && wall_stiffness > 0.0) {
            return Err(ConfigError::new(
                format!("{key}.wall_stiffness"),
                format!("must be > 0, got {wall_stiffness}"),
            ));
        }
        Ok(Self {
            security_zone,
            stiffness,
            wall_stiffness,
            units,
            wall,
            damping: 0.0,
        })
    }

    /// The same law with a normal dashpot of damping ratio `zeta` (≥ 0, finite) inside the zone.
    pub fn with_damping(mut self, zeta: f64, key: &str) -> Result<Self, ConfigError> {
        if !(zeta.is_finite() && zeta >= 0.0) {
            return Err(ConfigError::new(
                format!("{key}.damping"),
                format!("a damping ratio ≥ 0, got {zeta}"),
            ));
        }
        self.damping = zeta;
        Ok(self)
    }

    /// Undamped rebound time in the zone for an approach at speed `v`: with the force
    /// F = (x/ρ)²/ε at penetration x, the turning point is x_m = (3 m* v² ε ρ²/2)^{1/3} and the
    /// time in the zone 2 (x_m/v) ∫₀¹ du/√(1−u³) = 2.804 x_m/v.
    pub fn contact_time(&self, m_eff: f64, v: f64) -> f64 {
        let eps = match self.units {
            ShortRangeUnits::Force => self.stiffness,
            ShortRangeUnits::PerUnitMass => self.stiffness / (2.0 * m_eff),
        };
        let rho = self.security_zone;
        let xm = (1.5 * m_eff * v * v * eps * rho * rho).cbrt();
        2.804 * xm / v
    }
}

impl<D: Dim> ForceLaw<D> for ShortRangeParams {
    fn pair_reach(&self) -> f64 {
        self.security_zone
    }

    fn wall_reach(&self) -> f64 {
        match self.wall {
            ShortRangeWall::Image => 0.5 * self.security_zone,
            ShortRangeWall::Distance => self.security_zone,
        }
    }

    #[inline]
    fn force(&self, c: &Contact<D>, _shear: &mut D::Vector, _dt: f64) -> (f64, D::Vector) {
        let rho = self.security_zone;
        // `rate`: |d bracket / d gap| (the image wall's bracket moves twice as fast).
        let (bracket, eps, mass, rate) = if c.is_wall {
            match self.wall {
                ShortRangeWall::Image => (
                    (2.0 * c.r_i + rho - 2.0 * c.dist) / rho,
                    self.wall_stiffness,
                    c.m_eff,
                    2.0 / rho,
                ),
                ShortRangeWall::Distance => (
                    (c.r_i + rho - c.dist) / rho,
                    self.wall_stiffness,
                    c.m_eff,
                    1.0 / rho,
                ),
            }
        } else {
            (
                (c.r_i + c.r_j + rho - c.dist) / rho,
                self.stiffness,
                2.0 * c.m_eff,
                1.0 / rho,
            )
        };
        if bracket <= 0.0 {
            return (0.0, D::zero());
        }
        let scale = match self.units {
            ShortRangeUnits::Force => 1.0,
            ShortRangeUnits::PerUnitMass => mass,
        };
        let spring = scale * bracket * bracket / eps;
        if self.damping == 0.0 {
            return (spring, D::zero());
        }
        // Local stiffness k = |dF/d gap| = 2 (scale/ε) bracket · rate; dashpot 2ζ√(k m*).
        let k = 2.0 * scale * bracket * rate / eps;
        let damp = 2.0 * self.damping * (k * c.m_eff).sqrt();
        ((spring - damp * c.vn).max(0.0), D::zero())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dim::D3;
    use nalgebra::Vector3;

    /// A contact at centre distance `dist` (wall: to the face) with normal velocity `vn`.
    fn contact(dist: f64, vn: f64, is_wall: bool) -> Contact<D3> {
        let r = 0.3175;
        Contact {
            en: Vector3::new(1.0, 0.0, 0.0),
            dist,
            overlap: if is_wall { r - dist } else { 2.0 * r - dist },
            r_i: r,
            r_j: if is_wall { 0.0 } else { r },
            r_eff: if is_wall { r } else { 0.5 * r },
            m_eff: if is_wall { 0.1528 } else { 0.0764 },
            vn,
            vt: Vector3::zeros(),
            is_wall,
        }
    }

    /// The dashpot: with ζ = 0 the force is the papers' law bitwise; with ζ > 0 it is
    /// `spring − c v_n` with c = 2ζ√(k m*), k = |dF/d gap| checked against a central difference
    /// of the spring force (for pairs and for the image wall, whose bracket moves twice as fast),
    /// and it never pulls (clamped at 0 on fast separation).
    #[test]
    fn damping_is_a_dashpot_on_the_local_stiffness() {
        let rho = 0.06858;
        let law = ShortRangeParams::new(rho, 5e-7, 5e-7, ShortRangeUnits::Force, ShortRangeWall::Image, "c").unwrap();
        let damped = law.clone().with_damping(0.1, "c").unwrap();
        let shear = Vector3::zeros();
        for (is_wall, dist) in [(false, 0.635 + 0.4 * rho), (true, 0.3175 + 0.2 * rho)] {
            let f = |l: &ShortRangeParams, d: f64, vn: f64| ForceLaw::<D3>::force(l, &contact(d, vn, is_wall), &mut shear.clone(), 1e-5).0;
            let spring = f(&law, dist, -3.0);
            assert_eq!(spring, f(&law, dist, 0.0));
            let e = 1e-7;
            let k = (f(&law, dist - e, 0.0) - f(&law, dist + e, 0.0)) / (2.0 * e);
            let c = 2.0 * 0.1 * (k * contact(dist, 0.0, is_wall).m_eff).sqrt();
            for vn in [-3.0, 0.5] {
                let got = f(&damped, dist, vn);
                let want = spring - c * vn;
                assert!((got - want).abs() < 1e-6 * spring, "wall {is_wall} vn {vn}: {got} vs {want}");
            }
            assert_eq!(f(&damped, dist, 1e6), 0.0, "a dashpot that would pull is clamped");
        }
        assert!(law.clone().with_damping(-0.1, "collisions").unwrap_err().to_string().contains("collisions.damping"));
        assert!(law.with_damping(f64::NAN, "collisions").is_err());
    }
}
