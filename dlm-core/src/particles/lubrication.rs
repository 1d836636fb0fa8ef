//! Lubrication correction for the film the grid does not resolve (scene table `[lubrication]`).
//!
//! # Why
//! As two surfaces close in, the fluid squeezed out of the gap δ resists with a force that grows
//! like 1/δ (sphere, 3D) or δ^{−3/2} (disk, 2D). The DLM/FD step resolves that film only while it
//! spans a cell or more: below δ ≈ h the resolved resistance stalls, a sphere reaches the contact
//! model with most of its approach speed, and a conservative repulsion (the seed's short-range
//! force) hands it back: measured (dlm-core/tests/coupling.rs), a sphere of d = 8 h landing at
//! St ≈ 1.1 rebounded at 35 % of its impact speed (30 % with a spring–dashpot of e = 0.9), while
//! experiments (Joseph et al. 2001, J. Fluid Mech. 433; Gondret, Lance & Petit 2002, Phys. Fluids
//! 14) and ten Cate et al. (2002, Phys. Fluids 14) show no rebound below St = ρs d U/(9μ) ≈ 10 (Legendre et al. 2006, Chem. Eng. Sci. 61, fit e_wet/e_dry ≈ exp(−35/St)).
//! Interface-resolved codes add the unresolved part of the film force (Breugem 2010, ASME
//! FEDSM-ICNMM2010-30634; Kempe & Fröhlich 2012, J. Fluid Mech. 709; Costa et al. 2015, Phys. Rev. E 92);
//! so does this module.
//!
//! # The force
//! For a pair (or a particle and a solid box face) whose surfaces are δ apart, with normal relative
//! velocity v_n and effective radius R* = R_i R_j/(R_i + R_j) (wall: R* = R_i),
//!
//! ```text
//! F = −[λ(max(δ, δ_σ)) − λ(δ_c)] v_n n        for δ < δ_c (zero beyond),
//! 3D (sphere, Brenner 1961; Cox & Brenner 1967, leading term):  λ(δ) = 6π μ R*² / δ
//! 2D (disk per unit length, Reynolds film):                     λ(δ) = 3√2 π μ (R*/δ)^{3/2}
//! ```
//!
//! μ = ρf ν. δ_c = `cutoff_cells`·h: the resolved flow is taken to carry the film force above it,
//! and subtracting λ(δ_c) makes the correction start from zero. δ_σ = `roughness`·R*: below it (and
//! in overlap) the coefficient is held at its δ_σ value, the regularisation the works above use
//! to stand for surface roughness. The 2D coefficient follows from the
//! Reynolds equation for a cylinder near a plane with gap δ + x²/(2R*): p = 6μ v R*/gap², whose
//! integral gives the λ above (the same derivation for the sphere gives 6πμR*²/δ).
//!
//! Subtracting λ(δ_c) assumes the resolved force stops growing below δ_c, as the
//! volume-fraction surface's does. The marker surface's keeps growing, like the film law at a gap
//! widened by a fraction of a cell, s = `resolved_shift_cells`·h (default
//! [`DEFAULT_RESOLVED_SHIFT_CELLS`] = 0.25 for spheres on the marker surface, a calibration; none
//! in 2D, not measured there), and the correction is then the part of the film law it misses,
//!
//! ```text
//! F = −([λ(g) − λ(g + s)] − [λ(δ_c) − λ(δ_c + s)]) v_n n,   g = max(δ, δ_σ),   for δ < δ_c,
//! ```
//!
//! again zero at δ_c, tending to λ(δ) as δ → 0, and the form above as s → ∞.
//!
//! With the leading term alone a particle that enters the film at speed U stops, if nothing else
//! acts, where ln(δ_c/δ) − 1 + δ/δ_c = St_c = 2 ρs R U/(9 μ) (3D, wall): at St ≲ 1 well inside the
//! film, without reaching the contact model at speed.
//!
//! # Time integration
//! The coefficient reaches 6πμR*²/δ_σ, far beyond what an explicit force held over a fluid step
//! tolerates (λΔt/M ≫ 1), so the force enters the DLM step's particle balance implicitly:
//! [`Resistance`] is `F = f − C V` with C = Σ c' n nᵀ, and the particle solve becomes
//! (𝕄 + C Δt) q = … + f Δt, unconditionally stable. The gap and the normal are taken at the start
//! of the step (like the contact force). For a pair the partner's velocity is taken explicitly
//! through the pair's centre-of-mass velocity V_cm (which the pair force does not change):
//! F_i = −c (M/m_j) n n·(V_i − V_cm), M = m_i + m_j. For an isolated pair this relaxes the relative
//! normal velocity by exactly 1/(1 + cΔt/m*) per step, the implicit Euler step of m* v̇ = −c v,
//! and conserves the pair's momentum. A fixed or prescribed partner has infinite mass
//! (V_cm = its velocity, factor 1). Only the normal (squeeze) term is modelled; the tangential
//! and rotational film terms, which diverge only like ln δ, are left to the resolved flow.
//!
//! # Limits
//! Used without `[dem]` (the contact force is then an external force of the same DLM step); with
//! DEM sub-steps the particles are re-integrated under held loads and the correction would have
//! to live in the sub-steps, which is not implemented (the scene is rejected).
//!
//! Measured on ten Cate E4 (St = 4.1) at d = 6 h, Δt = 0.5 ms (`scenes/ten-cate-e4.toml` with
//! `grid.h = 0.0025`): the film stops the sphere at δ = 0.016 R without contact, but the *resolved*
//! force then stays upward at ≈ 6 W' for some 20 ms after the stop and lifts the sphere at up to
//! 34 % of u_max (to δ ≈ 0.18 R) before it settles back. With the incremental (lagged) multiplier
//! switched off the sphere instead reaches the spring (0.9 % R) and separates by 0.002 R at 13 %
//! of u_max: the persistent upward force comes from the lagged multiplier of the deceleration,
//! re-applied after the particle stopped (an open problem of the DLM step, not of this model).
//! The 3D coupling test (St = 1.1, Δt = 2 ms) stays below 2e-5.

use super::config::ParticleConfigError;
use super::particle::Particle;
use dem_collisions::cell_list::CellList;
use dem_collisions::{AxisBoundary, Dim, FaceKind, Walls};
use serde::{Deserialize, Serialize};

/// `[lubrication]` as read from a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LubricationConfig {
    /// δ_c in cells: the correction acts on gaps below `cutoff_cells`·h.
    pub cutoff_cells: f64,
    /// δ_σ / R*: the gap is held at this fraction of the effective radius below it.
    pub roughness: f64,
    /// s/h: below the cutoff the resolved film force is taken to be the film law at the gap
    /// widened by s (module doc). Default [`DEFAULT_RESOLVED_SHIFT_CELLS`] for spheres on the
    /// marker surface; none otherwise (the resolved force is taken to stop growing at δ_c).
    #[serde(default)]
    pub resolved_shift_cells: Option<f64>,
}

/// The marker surface's resolved film, as a widened gap, in cells (spheres): s = 0.25 h. Fitted on
/// one case, a sphere (d = 8 h, ρs/ρf = 1.5) settling onto a wall at Re ≈ 0.002, where it puts
/// the total drag at −3 … +9 % of Brenner's from 0.8 h down to 0.08 h (0.18 h: −7 … +3 %);
/// validated on the same sphere at ρs/ρf = 3, four times faster: −4.2 … +3.3 %
/// (docs/surface-study.md, "Narrow gaps").
pub const DEFAULT_RESOLVED_SHIFT_CELLS: f64 = 0.25;

/// The default `resolved_shift_cells` of a scene's surface in `dim` dimensions.
pub fn default_resolved_shift(surface: super::SurfaceTreatment, dim: usize) -> Option<f64> {
    (surface == super::SurfaceTreatment::Markers && dim == 3).then_some(DEFAULT_RESOLVED_SHIFT_CELLS)
}

/// Validated lubrication parameters.
#[derive(Clone, Debug)]
pub struct Lubrication {
    /// Dynamic viscosity μ = ρf ν.
    pub viscosity: f64,
    /// δ_c (length).
    pub cutoff: f64,
    /// δ_σ / R*.
    pub roughness: f64,
    /// s (length): the resolved film force is taken as the film law at δ + s below δ_c; `None`:
    /// taken to stop growing at δ_c.
    pub resolved_shift: Option<f64>,
    /// Largest coefficient used in the last evaluation (for diagnostics).
    pub max_coefficient: f64,
    /// Pair and wall films active in the last evaluation.
    pub active: usize,
    cells: CellList,
}

/// The implicit lubrication load on one particle: F = `force` − `matrix`·V (matrix symmetric
/// positive semi-definite, D × D in the leading block).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Resistance<D: Dim> {
    /// C = Σ c' n nᵀ.
    pub matrix: [[f64; 3]; 3],
    /// f = Σ c' n (n·V_ref).
    pub force: D::Vector,
}

impl<D: Dim> Default for Resistance<D> {
    fn default() -> Self {
        Self { matrix: [[0.0; 3]; 3], force: D::zero() }
    }
}

impl<D: Dim> Resistance<D> {
    fn add(&mut self, c: f64, n: D::Vector, v_ref: D::Vector) {
        for a in 0..D::N {
            for b in 0..D::N {
                self.matrix[a][b] += c * n[a] * n[b];
            }
        }
        self.force += n * (c * D::dot(n, v_ref));
    }
}

impl LubricationConfig {
    /// Validate against the grid spacing `h`, the fluid (ρf, kinematic ν) and the smallest
    /// particle radius; `default_shift` is the surface's `resolved_shift_cells` when the scene
    /// gives none ([`default_resolved_shift`]). Errors name the key.
    pub fn validate(&self, h: f64, fluid_density: f64, kinematic_viscosity: f64, r_min: f64, default_shift: Option<f64>) -> Result<Lubrication, ParticleConfigError> {
        let invalid = |key: &str, message: String| ParticleConfigError::Invalid { key: key.into(), message };
        if !(self.cutoff_cells.is_finite() && self.cutoff_cells > 0.0) {
            return Err(invalid("lubrication.cutoff_cells", format!("must be > 0 (the correction acts below cutoff_cells·h), got {}", self.cutoff_cells)));
        }
        if !(self.roughness.is_finite() && self.roughness > 0.0 && self.roughness < 1.0) {
            return Err(invalid("lubrication.roughness", format!("must be in (0, 1) (a fraction of the effective radius), got {}", self.roughness)));
        }
        if !(kinematic_viscosity.is_finite() && kinematic_viscosity > 0.0) {
            return Err(invalid("lubrication", "needs a viscous fluid (fluid.viscosity > 0)".into()));
        }
        if let Some(s) = self.resolved_shift_cells
            && !(s.is_finite() && s > 0.0)
        {
            return Err(invalid("lubrication.resolved_shift_cells", format!("must be > 0 (the resolved film's gap widening, in cells), got {s}")));
        }
        let cutoff = self.cutoff_cells * h;
        // The smallest film (two smallest particles, R* = r_min/2) must have δ_σ < δ_c.
        if self.roughness * 0.5 * r_min >= cutoff {
            return Err(invalid(
                "lubrication.roughness",
                format!(
                    "roughness·R* = {:.3e} is not below the cutoff {:.3e} = cutoff_cells·h: the correction would vanish",
                    self.roughness * 0.5 * r_min,
                    cutoff
                ),
            ));
        }
        Ok(Lubrication {
            viscosity: fluid_density * kinematic_viscosity,
            cutoff,
            roughness: self.roughness,
            resolved_shift: self.resolved_shift_cells.or(default_shift).map(|s| s * h),
            max_coefficient: 0.0,
            active: 0,
            cells: CellList::new(),
        })
    }
}

impl Lubrication {
    /// The leading-order film resistance λ(δ) of the module doc.
    pub fn film<D: Dim>(&self, r_eff: f64, gap: f64) -> f64 {
        if D::N == 3 {
            6.0 * std::f64::consts::PI * self.viscosity * r_eff * r_eff / gap
        } else {
            3.0 * std::f64::consts::SQRT_2 * std::f64::consts::PI * self.viscosity * (r_eff / gap).powf(1.5)
        }
    }

    /// Correction coefficient for surfaces `gap` apart (negative: overlap), zero for gap ≥ δ_c:
    /// λ(g) − λ(δ_c), or with the resolved film's widening s, [λ(g) − λ(g + s)] − [λ(δ_c) −
    /// λ(δ_c + s)]; g = max(δ, δ_σ) (module doc).
    pub fn coefficient<D: Dim>(&self, r_eff: f64, gap: f64) -> f64 {
        if gap >= self.cutoff {
            return 0.0;
        }
        let g = gap.max(self.roughness * r_eff);
        let film = |d: f64| self.film::<D>(r_eff, d);
        match self.resolved_shift {
            None => (film(g) - film(self.cutoff)).max(0.0),
            Some(s) => ((film(g) - film(g + s)) - (film(self.cutoff) - film(self.cutoff + s))).max(0.0),
        }
    }

    /// The implicit loads on every particle at the current positions and velocities (the
    /// partner's velocity enters through the pair's centre-of-mass velocity; see the module
    /// doc). Pairs by cell list (O(N)), walls on every solid face; in particle order, serial, so
    /// the result does not depend on the thread count.
    pub fn resistances<D: Dim>(&mut self, particles: &[Particle<D>], walls: &Walls<D>) -> Vec<Resistance<D>> {
        let n = particles.len();
        let mut out = vec![Resistance::<D>::default(); n];
        self.active = 0;
        self.max_coefficient = 0.0;
        let mass = |p: &Particle<D>| if p.motion.is_free() { p.mass() } else { f64::INFINITY };
        // Walls.
        for (i, p) in particles.iter().enumerate() {
            if !p.motion.is_free() {
                continue;
            }
            for a in 0..D::N {
                let (lo, hi) = match walls.axes[a] {
                    AxisBoundary::Periodic => continue,
                    AxisBoundary::Faces { lo, hi } => (lo, hi),
                };
                for (upper, kind) in [(false, lo), (true, hi)] {
                    if kind == FaceKind::Open {
                        continue;
                    }
                    let dist = if upper { walls.hi[a] - p.position[a] } else { p.position[a] - walls.lo[a] };
                    let c = self.coefficient::<D>(p.radius, dist - p.radius);
                    if c > 0.0 {
                        let mut en = D::zero();
                        en[a] = if upper { -1.0 } else { 1.0 };
                        out[i].add(c, en, D::zero());
                        self.active += 1;
                        self.max_coefficient = self.max_coefficient.max(c);
                    }
                }
            }
        }
        // Pairs.
        if n < 2 {
            return out;
        }
        let r_max = particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        let positions: Vec<D::Vector> = particles.iter().map(|p| p.position).collect();
        self.cells.build(&positions, walls, 2.0 * r_max + self.cutoff);
        let mut nb = [0usize; 27];
        for i in 0..n {
            let pi = &particles[i];
            let k = self.cells.neighbour_cells(self.cells.cell_of(i), &mut nb);
            for &cell in &nb[..k] {
                for &j32 in self.cells.cell(cell) {
                    let j = j32 as usize;
                    if j <= i {
                        continue;
                    }
                    let pj = &particles[j];
                    let (mi, mj) = (mass(pi), mass(pj));
                    if mi.is_infinite() && mj.is_infinite() {
                        continue;
                    }
                    let d = walls.displacement(pi.position, pj.position);
                    let dist = D::norm(d);
                    if dist == 0.0 {
                        continue;
                    }
                    let r_eff = pi.radius * pj.radius / (pi.radius + pj.radius);
                    let c = self.coefficient::<D>(r_eff, dist - pi.radius - pj.radius);
                    if c <= 0.0 {
                        continue;
                    }
                    let en = d * (1.0 / dist);
                    // Pair centre-of-mass velocity (a non-free partner: its own velocity).
                    let v_cm = if mi.is_infinite() {
                        pi.velocity
                    } else if mj.is_infinite() {
                        pj.velocity
                    } else {
                        (pi.velocity * mi + pj.velocity * mj) * (1.0 / (mi + mj))
                    };
                    if mi.is_finite() {
                        let f = if mj.is_finite() { (mi + mj) / mj } else { 1.0 };
                        out[i].add(c * f, en, v_cm);
                    }
                    if mj.is_finite() {
                        let f = if mi.is_finite() { (mi + mj) / mi } else { 1.0 };
                        out[j].add(c * f, en, v_cm);
                    }
                    self.active += 1;
                    self.max_coefficient = self.max_coefficient.max(c);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{Motion, Particle};
    use dem_collisions::{D2, D3};

    fn lub(cutoff: f64, roughness: f64) -> Lubrication {
        LubricationConfig { cutoff_cells: 1.0, roughness, resolved_shift_cells: None }.validate(cutoff, 1.0, 0.05, 0.1, None).unwrap()
    }

    /// The coefficient is the leading lubrication term minus its value at the cutoff: 6πμR*²/δ
    /// (3D) and 3√2πμ(R*/δ)^{3/2} (2D) to 1e-14; zero at and beyond δ_c; held below δ_σ.
    #[test]
    fn coefficient_matches_the_film_laws() {
        let l = lub(0.02, 1e-2);
        let (mu, r) = (0.05, 0.1);
        let pi = std::f64::consts::PI;
        let d = 0.005;
        let c3 = 6.0 * pi * mu * r * r * (1.0 / d - 1.0 / 0.02);
        assert!((l.coefficient::<D3>(r, d) / c3 - 1.0).abs() < 1e-14);
        let c2 = 3.0 * 2f64.sqrt() * pi * mu * r.powf(1.5) * (d.powf(-1.5) - 0.02f64.powf(-1.5));
        assert!((l.coefficient::<D2>(r, d) / c2 - 1.0).abs() < 1e-14);
        assert_eq!(l.coefficient::<D3>(r, 0.02), 0.0);
        assert_eq!(l.coefficient::<D3>(r, 0.5), 0.0);
        let held = l.coefficient::<D3>(r, 1e-3);
        assert_eq!(l.coefficient::<D3>(r, 1e-4), held);
        assert_eq!(l.coefficient::<D3>(r, -1e-3), held);
        assert!(held > c3);
    }

    /// Wall: a free sphere near the floor gets C = c e_z e_zᵀ, f = 0; a sphere beyond the cutoff
    /// and one near an open or periodic face get nothing.
    #[test]
    fn wall_film() {
        let mut l = lub(0.02, 1e-2);
        let walls = Walls::<D3>::closed(D3::from_slice(&[0.0; 3]), D3::from_slice(&[1.0; 3])).with_periodic(0);
        let ps = vec![
            Particle::<D3>::new(0, 0.1, 2.0, D3::from_slice(&[0.5, 0.5, 0.11]), Motion::Free),
            Particle::<D3>::new(1, 0.1, 2.0, D3::from_slice(&[0.5, 0.5, 0.5]), Motion::Free),
            Particle::<D3>::new(2, 0.1, 2.0, D3::from_slice(&[0.005, 0.5, 0.7]), Motion::Free),
        ];
        let r = l.resistances(&ps, &walls);
        let c = l.coefficient::<D3>(0.1, 0.01);
        assert!(c > 0.0);
        assert!((r[0].matrix[2][2] - c).abs() < 1e-12 * c);
        assert_eq!(r[0].matrix[0][0], 0.0);
        assert_eq!(r[0].force, D3::zero());
        assert_eq!(r[1], Resistance::default());
        assert_eq!(r[2], Resistance::default());
        assert_eq!(l.active, 1);
    }

    /// Pair: implicit Euler of the two particles' normal motion under F_i = f_i − C_i V_i
    /// conserves the pair's momentum to round-off and relaxes the relative normal velocity by
    /// exactly 1/(1 + cΔt/m*) (unequal masses); the tangential relative velocity is untouched.
    #[test]
    fn pair_film_is_implicit_and_conserves_momentum() {
        let mut l = lub(0.02, 1e-2);
        let walls = Walls::<D3>::closed(D3::from_slice(&[0.0; 3]), D3::from_slice(&[1.0; 3]));
        let mut a = Particle::<D3>::new(0, 0.1, 2.0, D3::from_slice(&[0.4, 0.5, 0.5]), Motion::Free);
        let mut b = Particle::<D3>::new(1, 0.05, 3.0, D3::from_slice(&[0.4 + 0.15 + 0.004, 0.5, 0.5]), Motion::Free);
        a.velocity = D3::from_slice(&[1.0, 0.3, 0.0]);
        b.velocity = D3::from_slice(&[-0.5, 0.0, 0.2]);
        let ps = vec![a.clone(), b.clone()];
        let r = l.resistances(&ps, &walls);
        let dt = 0.01;
        // (m + C Δt) V' = m V + f Δt, per particle.
        let step = |p: &Particle<D3>, r: &Resistance<D3>| {
            let m = p.mass();
            let lhs = nalgebra::Matrix3::from_fn(|i, j| if i == j { m } else { 0.0 } + r.matrix[i][j] * dt);
            let rhs = p.velocity * m + r.force * dt;
            lhs.lu().solve(&rhs).unwrap()
        };
        let (va, vb) = (step(&a, &r[0]), step(&b, &r[1]));
        let p0 = a.velocity * a.mass() + b.velocity * b.mass();
        let p1 = va * a.mass() + vb * b.mass();
        assert!((p1 - p0).norm() < 1e-14 * p0.norm());
        let m_eff = a.mass() * b.mass() / (a.mass() + b.mass());
        let c = l.coefficient::<D3>(0.1 * 0.05 / 0.15, 0.004);
        let rel0 = a.velocity[0] - b.velocity[0];
        let rel1 = va[0] - vb[0];
        assert!((rel1 / rel0 - 1.0 / (1.0 + c * dt / m_eff)).abs() < 1e-12, "{} {}", rel1 / rel0, 1.0 / (1.0 + c * dt / m_eff));
        assert!((va[1] - a.velocity[1]).abs() < 1e-15 && (vb[2] - b.velocity[2]).abs() < 1e-15);
    }

    /// Bad keys are named.
    #[test]
    fn validation_names_keys() {
        let bad = |c: f64, s: f64, w: Option<f64>| LubricationConfig { cutoff_cells: c, roughness: s, resolved_shift_cells: w }.validate(0.01, 1.0, 0.01, 0.1, None).unwrap_err().to_string();
        assert!(bad(0.0, 0.01, None).contains("lubrication.cutoff_cells"));
        assert!(bad(1.0, 0.0, None).contains("lubrication.roughness"));
        assert!(bad(1.0, 0.5, None).contains("lubrication.roughness"));
        assert!(bad(1.0, 0.01, Some(0.0)).contains("lubrication.resolved_shift_cells"));
        assert!(bad(1.0, 0.01, Some(f64::NAN)).contains("lubrication.resolved_shift_cells"));
    }

    /// With the resolved film's widening s the coefficient is [λ(δ) − λ(δ + s)] − [λ(δ_c) −
    /// λ(δ_c + s)] (3D, to 1e-14): zero at the cutoff, continuous there, and as δ → 0 it grows
    /// like λ(δ) itself; the scene's value wins over the surface's default.
    #[test]
    fn resolved_shift_widens_the_subtracted_film() {
        let h = 0.02;
        let l = LubricationConfig { cutoff_cells: 1.0, roughness: 1e-3, resolved_shift_cells: None }.validate(h, 1.0, 0.05, 0.1, Some(0.2)).unwrap();
        assert_eq!(l.resolved_shift, Some(0.2 * h));
        let (mu, r, s) = (0.05, 0.1, 0.2 * h);
        let lam = |d: f64| 6.0 * std::f64::consts::PI * mu * r * r / d;
        for d in [0.002, 0.005, 0.01, 0.019] {
            let want = (lam(d) - lam(d + s)) - (lam(h) - lam(h + s));
            assert!((l.coefficient::<D3>(r, d) / want - 1.0).abs() < 1e-14, "δ = {d}");
        }
        assert_eq!(l.coefficient::<D3>(r, h), 0.0);
        assert!(l.coefficient::<D3>(r, h * (1.0 - 1e-9)) < 1e-6 * lam(h));
        let tiny = 2e-4;
        assert!((l.coefficient::<D3>(r, tiny) / lam(tiny) - 1.0).abs() < 0.2);
        let own = LubricationConfig { cutoff_cells: 1.0, roughness: 1e-3, resolved_shift_cells: Some(0.5) }.validate(h, 1.0, 0.05, 0.1, Some(0.2)).unwrap();
        assert_eq!(own.resolved_shift, Some(0.5 * h));
        assert_eq!(default_resolved_shift(crate::particles::SurfaceTreatment::Markers, 3), Some(DEFAULT_RESOLVED_SHIFT_CELLS));
        assert_eq!(default_resolved_shift(crate::particles::SurfaceTreatment::Markers, 2), None);
        assert_eq!(default_resolved_shift(crate::particles::SurfaceTreatment::VolumeFraction, 3), None);
    }
}
