//! The set of particles and its settings: the hooks the coupling stages call (contact loads,
//! lubrication), the DLM step's entry point and the failures of the particle stages. The DLM
//! step itself is split by job: `projection` (the rigid projection), `multiplier` (the lagged
//! multiplier), `footprint_cache` (the step's footprints), `follow_motion` (the correction to the
//! DEM's motion), `initial_velocity`, `output` (summary, history, solid fraction) and
//! `checkpoint_state`; equations in the module doc of `particles`.

use super::footprint::{DEFAULT_SAMPLES, FaceWeight, Interp};
use super::footprint_cache::CachedFootprint;
use super::lubrication::Resistance;
use super::multiplier::LagFace;
use super::particle::Particle;
use super::step_context::StepContext;
use crate::fluid::VelocityField;
use dem_collisions::cell_list::CellList;
use dem_collisions::Dim;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Sub-cell samples per axis of the marker surface's interior footprint. Measured against 4 (the
/// volume fraction's): ten Cate E1's largest speed at d = 6 h changed by 0.002 % with 2 and 0.01 %
/// with 1; the towed disk's step dependence (tests/particles_markers.rs) was 1.86 % with 4, 1.79 %
/// with 2 and 2.25 % with 1. Two costs an eighth of four's sampling of the faces the surface cuts.
pub const INTERIOR_SAMPLES: usize = 2;

/// Failures of the DLM step.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ParticleError {
    /// A component array has the wrong length for the grid.
    #[error("velocity component {axis} has {found} entries, the grid needs {expected}")]
    VelocityLayout {
        /// Component.
        axis: usize,
        /// Entries the grid needs.
        expected: usize,
        /// Entries found.
        found: usize,
    },
    /// The particle's state became NaN or infinite.
    #[error("particle {id}: non-finite velocity or position")]
    NonFinite {
        /// Particle id.
        id: usize,
    },
    /// The centre left the box through a non-periodic face.
    #[error("particle {id} left the domain (centre at {position:?})")]
    ParticleLeftDomain {
        /// Particle id.
        id: usize,
        /// Centre.
        position: Vec<f64>,
    },
    /// The particle's footprint is empty or its rigid-motion system is singular (a particle
    /// much smaller than a cell, or outside the grid).
    #[error("particle {id}: empty or degenerate footprint on the grid (radius too small for h?)")]
    DegenerateFootprint {
        /// Particle id.
        id: usize,
    },
    /// `set_external_forces` got a list of the wrong length.
    #[error("external forces for {found} particles, the system has {expected}")]
    ExternalForceCount {
        /// Particles in the system.
        expected: usize,
        /// Entries given.
        found: usize,
    },
}

/// What one DLM step did.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize)]
pub struct DlmInfo {
    /// Iterations of the constraint solve: 1, the rigid projection is a direct per-particle
    /// elimination (no Uzawa loop; see the module doc).
    pub iterations: usize,
    /// max |u − (V + ω × r)| over the faces lying wholly inside one particle, after the step.
    pub constraint_residual: f64,
    /// Faces touched (Σ over particles of the footprint size).
    pub faces: usize,
    /// Largest Σ_p φ_p on a face before normalisation (> 1 only where footprints of touching
    /// or overlapping particles share a face; those faces are scaled to Σ = 1).
    pub max_fraction_sum: f64,
    /// max_p |V_p| d_p / ν at the end of this step.
    pub max_particle_reynolds: f64,
}

/// Rigid particles coupled to the fluid by the DLM/FD constraint.
#[derive(Clone, Debug)]
pub struct ParticleSystem<D: Dim> {
    /// The particles, in id order.
    pub particles: Vec<Particle<D>>,
    /// Sub-cell samples per axis of the footprint (see `footprint`).
    pub samples: usize,
    pub(super) external: Vec<(D::Vector, D::AngVector)>,
    pub(super) resistance: Vec<Resistance<D>>,
    /// Apply the incremental (lagged-multiplier) scheme when the fluid took the forcing from
    /// [`Self::fluid_face_forcing`] (see the module doc). Default true.
    pub incremental: bool,
    /// Footprint radius R − `retraction`·h (see the module doc; default
    /// [`default_retraction`] of the dimension).
    pub retraction: f64,
    /// The marker surface's curvature term: its markers lie on the sphere of radius
    /// R − (`retraction` + `marker_curvature`·h/R)·h ([`super::markers::retraction_at`]).
    pub marker_curvature: f64,
    /// Faces with a solid fraction below this are left out of the constraint (default
    /// [`DEFAULT_MIN_FRACTION`]).
    pub min_fraction: f64,
    /// Surface treatment (default [`SurfaceTreatment::Markers`]).
    pub boundary: SurfaceTreatment,
    pub(super) fraction_sum: [Vec<f64>; 3],
    pub(super) footprints: Vec<Vec<FaceWeight>>,
    /// With [`SurfaceTreatment::Interpolated`]: the interpolation of each footprint face,
    /// aligned with `footprints` (empty lists otherwise).
    pub(super) interps: Vec<Vec<Interp>>,
    /// With [`SurfaceTreatment::Markers`]: each footprint face's mean marker lever arm r̃_f,
    /// aligned with `footprints` (empty lists otherwise).
    pub(super) marker_arms: Vec<Vec<[f64; 3]>>,
    /// With [`SurfaceTreatment::Markers`]: per particle, the ball's solid-fraction footprint at
    /// tⁿ, the centre it was drawn at (bits) and the fluid's moments inside it at tⁿ,
    /// I_P(uⁿ) ([`Self::observe_interior`]).
    pub(super) interior: Vec<Option<Interior>>,
    /// With [`SurfaceTreatment::Markers`]: the multiplier on each particle's markers, per
    /// (marker, component), force per volume; it moves with the particle.
    pub(super) marker_lag: Vec<Vec<f64>>,
    /// The last marker step's summed mismatch μ per particle (the multiplier's increment is
    /// ρf μ/Δt).
    pub(super) marker_mu: Vec<Vec<f64>>,
    /// The marker footprint drawn when the multiplier was last spread, with the centre (bits) it
    /// was drawn at: the next marker step takes it when the particle has not moved since.
    pub(super) marker_cache: Vec<Option<([u64; 3], super::markers::MarkerFootprint)>>,
    /// Marker footprints of the step before (their lists, to draw the next ones into).
    pub(super) marker_spare: Vec<super::markers::MarkerFootprint>,
    /// Set by [`Self::set_motion_follows`]: the particles will move again after this step's
    /// DLM step (contact sub-steps), so the marker multiplier is spread once, at the positions
    /// they end the step at, instead of twice.
    pub(super) motion_follows: bool,
    /// Raw footprints (before the `min_fraction` cut) drawn by [`Self::impose_rigid_velocity`]
    /// at the particles' positions, taken by the next [`Self::project`] (the marker surface: by
    /// the next [`Self::observe_interior`], as the ball's interior) when nothing moved in between
    /// (its keys match bitwise), so the footprint is drawn once per step.
    pub(super) footprint_cache: Vec<CachedFootprint>,
    pub(super) lagged: Vec<Vec<LagFace>>,
    /// Emptied lists of the step before, reused for the next multiplier.
    pub(super) lag_spare: Vec<Vec<LagFace>>,
    pub(super) lag_applied: bool,
    pub(super) last_fluid_density: f64,
    pub(super) max_re: f64,
    pub(super) max_residual: f64,
    pub(super) steps: usize,
    /// Per particle: (largest |V| after a step, time it was reached).
    pub(super) max_speed: Vec<(f64, f64)>,
    /// Neighbour search for the faces footprints share (rebuilt each step).
    pub(super) cells: CellList,
}

/// The fluid inside a particle at tⁿ (marker surface).
#[derive(Clone, Debug)]
pub(super) struct Interior {
    /// Centre the footprint was drawn at, bitwise.
    pub(super) center: [u64; 3],
    /// Solid fraction of the ball on the faces.
    pub(super) footprint: Vec<FaceWeight>,
    /// I_P(uⁿ) = Σ φ h^D J_fᵀ u_f.
    pub(super) moments: super::rigid::Vec6,
}

/// How the constraint treats the faces at a particle's surface (scene key `particles.boundary`;
/// default [`SurfaceTreatment::Markers`] for fixed, prescribed and free particles, with
/// [`SurfaceTreatment::VolumeFraction`] kept as an option).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceTreatment {
    /// The footprint is the smooth solid fraction φ of the ball of radius R − retraction·h, and
    /// each face is moved by φ towards the rigid motion (see the module doc). At steady state
    /// every footprint face is rigid, so the effective body is a set of whole faces. An option
    /// (`boundary = "volume-fraction"`), with its own calibrated retraction
    /// ([`DEFAULT_RETRACTION_2D`], [`DEFAULT_RETRACTION_3D`]).
    VolumeFraction,
    /// Sharp interface: faces inside the ball are rigid and the first faces outside are set by
    /// linear interpolation between the surface and the next face outward
    /// ([`super::footprint::interpolated_faces`]); no retraction, no calibration, and a steady
    /// state that moves smoothly with the particle's position within its cell. Validated for
    /// fixed and prescribed bodies; experimental for free ones (module doc).
    Interpolated,
    /// The default. Markers attached to the particle on the sphere retracted by
    /// (`retraction` + `marker_curvature`·h/R)·h (by default [`DEFAULT_MARKER_RETRACTION`] and
    /// [`DEFAULT_MARKER_CURVATURE`]), the constraint carried to the faces by the regularised
    /// delta of Roma, Peskin & Berger (1999) ([`super::markers`]): a steady state that moves
    /// smoothly with the particle, for fixed, prescribed and free particles.
    #[default]
    Markers,
}

/// Default footprint retraction of disks (2D), in cells. With the incremental scheme every face
/// in the footprint ends up rigid at steady state, and the outermost such faces lie outside the
/// footprint radius, so the footprint is drawn at R − retraction·h to put the effective no-slip
/// surface near R. The value is a calibration, not a derivation (as is the retraction of the
/// forcing points in Breugem, J. Comput. Phys. 231 (2012)): 0.15 puts the drag averaged over 8
/// sub-cell positions within 0.6 % of Sangani & Acrivos for square cylinder arrays φ = 0.1, 0.3,
/// 0.4 at d ≈ 16 h (docs/accuracy.md). Scene key `particles.retraction`.
pub const DEFAULT_RETRACTION_2D: f64 = 0.15;

/// Default footprint retraction of spheres (3D), in cells; see [`DEFAULT_RETRACTION_2D`]. The
/// sphere arrays need more retraction than the cylinder arrays (their whole-face footprint acts
/// farther out), so the 3D value is fitted on its own, on the 8-position mean drag of Zick &
/// Homsy's simple cubic arrays at d ≈ 16 h: within 1.2 % for φ = 0.064, 0.216 and 0.45
/// (docs/accuracy.md).
pub const DEFAULT_RETRACTION_3D: f64 = 0.175;

/// The default footprint retraction for `dim` = 2 (disks) or 3 (spheres), in cells.
pub const fn default_retraction(dim: usize) -> f64 {
    if dim == 3 { DEFAULT_RETRACTION_3D } else { DEFAULT_RETRACTION_2D }
}

/// Default retraction of the marker surface ([`SurfaceTreatment::Markers`]) in 2D and 3D, in
/// cells: with the curvature term [`DEFAULT_MARKER_CURVATURE`] the markers lie on the sphere of
/// radius R − (a + b h/R) h, a = 0.28 (disks) or 0.30 (spheres). A calibration, fitted on the drag
/// of fixed periodic arrays across resolutions: the zero-error retraction of the square cylinder
/// arrays φ = 0.1 and 0.3 at 8–48 cells per diameter (2D) and of the simple cubic sphere array
/// φ = 0.064 at 8–16 (3D) is linear in h/R. Validated outside that set on the cylinder array
/// φ = 0.5, Schäfer & Turek's cylinder in a channel, the sphere array φ = 0.216 and ten Cate's
/// settling sphere (docs/surface-study.md). Breugem (J. Comput. Phys. 231 (2012)) found 0.3 for
/// his direct-forcing markers with the same kernel, the limit a of fine grids here.
pub const DEFAULT_MARKER_RETRACTION: [f64; 2] = [0.28, 0.30];

/// The marker surface's default curvature term b in 2D and 3D (see
/// [`DEFAULT_MARKER_RETRACTION`] and [`super::markers::retraction_at`]).
pub const DEFAULT_MARKER_CURVATURE: [f64; 2] = [0.40, 0.45];

/// The default curvature term of surface `boundary` in dimension `dim` (zero but for markers).
pub const fn default_marker_curvature_for(boundary: SurfaceTreatment, dim: usize) -> f64 {
    match boundary {
        SurfaceTreatment::Markers => DEFAULT_MARKER_CURVATURE[if dim == 2 { 0 } else { 1 }],
        _ => 0.0,
    }
}

/// The default retraction of surface `boundary` in dimension `dim`, in cells (for markers the
/// constant part a).
pub const fn default_retraction_for(boundary: SurfaceTreatment, dim: usize) -> f64 {
    match boundary {
        SurfaceTreatment::Markers => DEFAULT_MARKER_RETRACTION[if dim == 2 { 0 } else { 1 }],
        _ => default_retraction(dim),
    }
}

/// Default smallest solid fraction a face needs to take part in the constraint. With the
/// incremental scheme the multiplier of a face converges like (1 − φ)^steps, so faces with tiny
/// φ would take ~1/φ steps to settle; cutting them at 0.05 bounds that to ~100 steps at the price
/// of a 5 %-of-one-face jump when a face enters the footprint.
pub const DEFAULT_MIN_FRACTION: f64 = 0.05;

impl<D: Dim> ParticleSystem<D> {
    /// A system of the given particles (ids should be their indices).
    pub fn new(particles: Vec<Particle<D>>) -> Self {
        let n = particles.len();
        Self {
            particles,
            samples: DEFAULT_SAMPLES,
            external: vec![(D::zero(), D::AngVector::default()); n],
            resistance: vec![Resistance::default(); n],
            incremental: true,
            retraction: default_retraction_for(SurfaceTreatment::default(), D::N),
            marker_curvature: default_marker_curvature_for(SurfaceTreatment::default(), D::N),
            min_fraction: DEFAULT_MIN_FRACTION,
            boundary: SurfaceTreatment::default(),
            fraction_sum: [Vec::new(), Vec::new(), Vec::new()],
            footprints: Vec::new(),
            interps: Vec::new(),
            marker_arms: Vec::new(),
            interior: Vec::new(),
            marker_lag: Vec::new(),
            marker_mu: Vec::new(),
            marker_cache: Vec::new(),
            marker_spare: Vec::new(),
            motion_follows: false,
            footprint_cache: Vec::new(),
            lagged: vec![Vec::new(); n],
            lag_spare: Vec::new(),
            lag_applied: false,
            last_fluid_density: 0.0,
            max_re: 0.0,
            max_residual: 0.0,
            steps: 0,
            max_speed: vec![(0.0, 0.0); n],
            cells: CellList::new(),
        }
    }

    /// Record each particle's current speed |V| at `time` into the running maximum reported as
    /// `max_speed` in the summary. [`Self::dlm_step`] calls it; a caller that changes the
    /// velocities afterwards (DEM sub-steps) calls it again.
    pub fn observe_speeds(&mut self, time: f64) {
        self.max_speed.resize(self.particles.len(), (0.0, 0.0));
        for (m, p) in self.max_speed.iter_mut().zip(&self.particles) {
            let v = D::norm(p.velocity);
            if v > m.0 {
                *m = (v, time);
            }
        }
    }

    /// Hook for collisions (the dem-collisions crate): force and torque on each particle, in id
    /// order, to be applied during the next [`Self::dlm_step`] only (they are reset to zero
    /// afterwards, so stale contact forces never persist). Torque about the centre.
    pub fn set_external_forces(&mut self, forces: &[(D::Vector, D::AngVector)]) -> Result<(), ParticleError> {
        if forces.len() != self.particles.len() {
            return Err(ParticleError::ExternalForceCount { expected: self.particles.len(), found: forces.len() });
        }
        self.external.copy_from_slice(forces);
        Ok(())
    }

    /// Hook for the lubrication correction ([`super::lubrication`]): a load `F = f − C V` on each
    /// particle, in id order, taken implicitly in the next [`Self::dlm_step`] only (the free
    /// particle's solve becomes (𝕄 + C Δt) q = … + f Δt; reset afterwards).
    pub fn set_resistances(&mut self, r: &[Resistance<D>]) -> Result<(), ParticleError> {
        if r.len() != self.particles.len() {
            return Err(ParticleError::ExternalForceCount { expected: self.particles.len(), found: r.len() });
        }
        self.resistance.copy_from_slice(r);
        Ok(())
    }

    /// Record the fluid's momentum inside each particle, I_P(u) = Σ_f φ^P_f h^D J_fᵀ u_f, for the
    /// next DLM step's momentum balance (marker surface only; the simulation loop calls it right
    /// before each fluid step, when `u` is uⁿ and the particles are at Gⁿ). Without it the
    /// marker step takes the fluid inside as moving rigidly with the particle.
    pub fn observe_interior(&mut self, grid: &crate::grid::MacGrid<D>, bcs: &crate::grid::Boundaries, u: &[Vec<f64>; 3]) {
        if self.boundary != SurfaceTreatment::Markers {
            return;
        }
        let dv = grid.cell_volume();
        let samples = self.interior_samples();
        // The ball footprints drawn since the last step (the rigid velocity imposed after contact
        // sub-steps, [`Self::impose_rigid_velocity`]) are the ones needed here when nothing moved.
        let mut drawn = std::mem::take(&mut self.footprint_cache);
        drawn.resize_with(self.particles.len(), || None);
        self.interior = self
            .particles
            .par_iter()
            .zip(drawn.into_par_iter())
            .map(|(p, drawn)| {
                let center = p.position_xyz();
                let footprint = match drawn {
                    Some((key, fp)) if key == super::footprint_cache::FootprintKey::new(grid, bcs, center, p.radius, samples) => fp,
                    _ => super::footprint::ball_footprint(grid, bcs, center, p.radius, samples),
                };
                let mut moments = super::rigid::Vec6::zeros();
                for f in &footprint {
                    moments += super::rigid::jacobian_row::<D>(f) * (f.phi * dv * u[f.axis][f.idx]);
                }
                Some(Interior { center: center.map(f64::to_bits), footprint, moments })
            })
            .collect();
    }

    /// Tell the next [`Self::dlm_step`] whether the particles will be moved after it in the same
    /// step (DEM sub-steps followed by [`Self::apply_actual_motion`] or
    /// [`Self::respread_marker_lag`]): the marker surface then leaves its multiplier on the
    /// markers and spreads it to the faces only at the final positions.
    pub fn set_motion_follows(&mut self, follows: bool) {
        self.motion_follows = follows;
    }

    /// The marker surface: spread the multiplier kept on the markers to the faces at the
    /// particles' current positions (after something moved them since the DLM step). Does
    /// nothing for the other surfaces.
    pub fn respread_marker_lag(&mut self, grid: &crate::grid::MacGrid<D>, bcs: &crate::grid::Boundaries) {
        if self.boundary == SurfaceTreatment::Markers {
            self.lagged = self.spread_marker_lag(grid, bcs);
        }
    }

    /// Sub-cell samples per axis of the marker surface's interior footprint (the fluid's momentum
    /// inside the ball): the scene's `samples`, at most [`INTERIOR_SAMPLES`].
    pub(super) fn interior_samples(&self) -> usize {
        self.samples.min(INTERIOR_SAMPLES)
    }

    /// The footprints of the last DLM step (per particle, faces with their scaled fractions).
    pub fn footprints(&self) -> &[Vec<FaceWeight>] {
        &self.footprints
    }

    /// The DLM/FD step, called by the simulation loop right after each `NavierStokes::step`:
    /// `vel` holds ũ (the fluid's velocity at the new time) on entry and the constrained
    /// velocity on exit; particles advance from tⁿ to `ctx.time` = tⁿ⁺¹ = tⁿ + `ctx.dt`
    /// (prescribed motions are evaluated at `ctx.time`). `ctx.gravity` acts on the particles'
    /// excess mass only (the fluid's ρf g is in the reduced pressure). External (collision)
    /// forces set by [`Self::set_external_forces`] and resistances set by
    /// [`Self::set_resistances`] are applied and then cleared.
    ///
    /// The loop, per step (the stages of `coupling`):
    /// ```text
    /// particles.fluid_face_forcing(&mut ns.face_forcing); // λⁿ on the fluid (incremental scheme)
    /// ns.step(dt)?;
    /// particles.set_external_forces(&contacts)?;         // optional (collisions)
    /// let info = particles.dlm_step(&ctx, &mut ns.vel)?;
    /// ```
    pub fn dlm_step(&mut self, ctx: &StepContext<'_, D>, vel: &mut VelocityField) -> Result<DlmInfo, ParticleError> {
        self.project(ctx, &mut vel.u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::FluidParams;
    use dem_collisions::Angular;
    use crate::grid::{Boundaries, MacGrid};
    use crate::particles::{Motion, PrescribedMotion};
    use dem_collisions::{D2, D3};

    /// Puts `sys` on the volume-fraction surface with its own default retraction (the tests
    /// below check that surface's identities).
    fn on_volume_fraction<D: Dim>(sys: &mut ParticleSystem<D>) {
        (sys.boundary, sys.retraction, sys.marker_curvature) = (SurfaceTreatment::VolumeFraction, default_retraction(D::N), 0.0);
    }

    fn grid<D: Dim>() -> MacGrid<D> {
        MacGrid::<D>::new(&[20, 20, 20], 0.1, &[0.0, 0.0, 0.0])
    }

    /// A velocity field filled from a function of (component, position).
    fn field<D: Dim>(g: &MacGrid<D>, f: impl Fn(usize, [f64; 3]) -> f64) -> [Vec<f64>; 3] {
        let mut u = [Vec::new(), Vec::new(), Vec::new()];
        for a in 0..D::N {
            let fd = g.face_dims(a);
            u[a] = (0..g.num_faces(a)).map(|i| f(a, g.face_center(a, MacGrid::<D>::unidx(fd, i)))).collect();
        }
        u
    }

    fn total_momentum<D: Dim>(g: &MacGrid<D>, u: &[Vec<f64>; 3]) -> [f64; 3] {
        let mut m = [0.0; 3];
        for a in 0..D::N {
            m[a] = u[a].iter().sum::<f64>() * g.cell_volume();
        }
        m
    }

    /// One DLM step in a fluid of ρf = 1, ν = 0.01.
    fn project<D: Dim>(sys: &mut ParticleSystem<D>, g: &MacGrid<D>, bcs: &Boundaries, u: &mut [Vec<f64>; 3], gravity: [f64; 3], dt: f64, time: f64) -> DlmInfo {
        let fluid = FluidParams { density: 1.0, viscosity: 0.01, body_force: [0.0; 3] };
        sys.project(&StepContext { grid: g, bcs, fluid: &fluid, gravity, dt, time }, u).unwrap()
    }

    fn ball<D: Dim>(id: usize, x: [f64; 3], r: f64, rho: f64, m: Motion) -> Particle<D> {
        Particle::new(id, r, rho, D::from_slice(&x[..D::N]), m)
    }

    /// Rigid motion is reproduced exactly: a neutrally buoyant free particle in the field
    /// u = U₀ + ω₀ × (x − G) takes V = U₀, ω = ω₀ (to rounding, 1e-12) and leaves u unchanged.
    fn rigid_field_is_kept<D: Dim>() {
        let g = grid::<D>();
        let c = [1.03, 0.97, 1.01];
        let w0 = D::AngVector::from_xyz([0.3, -0.2, 0.7]);
        let u0 = [0.5, -0.25, 0.125];
        let mut u = field(&g, |a, x| {
            let r = D::from_slice(&[x[0] - c[0], x[1] - c[1], x[2] - c[2]][..D::N]);
            u0[a] + D::ang_cross(w0, r)[a]
        });
        let before = u.clone();
        let mut sys = ParticleSystem::new(vec![ball::<D>(0, c, 0.42, 1.0, Motion::Free)]);
        sys.particles[0].velocity = D::from_slice(&u0[..D::N]);
        sys.particles[0].angular_velocity = w0;
        let info = project(&mut sys, &g, &Boundaries::closed(), &mut u, [0.0; 3], 1e-3, 1e-3);
        let p = &sys.particles[0];
        for a in 0..D::N {
            assert!((p.velocity[a] - u0[a]).abs() < 1e-12, "{:?}", p.velocity);
            let d = u[a].iter().zip(&before[a]).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(d < 1e-12, "field changed by {d}");
        }
        assert!((p.angular_velocity - w0).norm() < 1e-12, "{:?}", p.angular_velocity);
        assert!(info.constraint_residual < 1e-12);
        assert!(D::norm(p.force_lambda) < 1e-8);
    }

    /// Exact momentum exchange for an arbitrary ũ and any density ratio (heavy, neutral, light):
    /// fluid momentum gained + (𝕄 − ρf A)(q − qⁿ) − (ρs − ρf)|P| g Δt = 0, and F_λ·Δt equals the fluid's
    /// momentum loss, to 1e-12 relative. Interior faces are rigid after the step.
    fn momentum_is_exchanged<D: Dim>() {
        let g = grid::<D>();
        for rho_s in [10.0, 1.0, 0.5] {
            let c = [1.01, 0.93, 1.07];
            let mut u = field(&g, |a, x| (3.0 * x[0] + a as f64).sin() * (2.0 * x[1]).cos() + 0.1 * x[2]);
            let before = u.clone();
            let grav = [0.0, -9.81, 0.0];
            let mut grav3 = grav;
            if D::N == 3 {
                grav3 = [0.0, 0.0, -9.81];
            }
            let mut sys = ParticleSystem::new(vec![ball::<D>(0, c, 0.35, rho_s, Motion::Free)]);
            on_volume_fraction(&mut sys); // the exact exchange over the φ-footprint (𝕄 − ρf A)
            sys.particles[0].velocity[0] = 0.2;
            let vn = sys.particles[0].velocity;
            let wn = sys.particles[0].angular_velocity;
            let dt = 1e-2;
            let info = project(&mut sys, &g, &Boundaries::closed(), &mut u, grav3, dt, dt);
            let p = &sys.particles[0];
            let mf = total_momentum(&g, &u);
            let m0 = total_momentum(&g, &before);
            // Particle excess momentum change (𝕄 − ρf A)(q − qⁿ) − (ρs − ρf)|P| g Δt.
            let mut dv = vn;
            for a in 0..D::N {
                dv[a] = p.velocity[a] - vn[a];
            }
            let dw = p.angular_velocity - wn;
            let mut dpp = [0.0; 3];
            for a in 0..D::N {
                dpp[a] = p.mass() * dv[a] - (rho_s - 1.0) * p.volume() * grav3[a] * dt;
            }
            for f in &sys.footprints()[0] {
                let r = D::from_slice(&f.r[..D::N]);
                dpp[f.axis] -= f.phi * g.cell_volume() * (dv + D::ang_cross(dw, r))[f.axis];
            }
            for a in 0..D::N {
                let dpf = mf[a] - m0[a];
                let scale = p.mass() * (1.0 + D::norm(p.velocity));
                assert!((dpf + dpp[a]).abs() < 1e-12 * scale, "rho_s {rho_s} axis {a}: {dpf} {}", dpp[a]);
                assert!((p.force_lambda[a] * dt + dpf).abs() < 1e-12 * scale);
            }
            assert!(info.constraint_residual < 1e-12, "{}", info.constraint_residual);
            let _ = grav;
        }
    }

    /// A particle in fluid at rest: a neutrally buoyant one stays at rest exactly; a heavy or
    /// light one gains exactly (1 − ρf/ρs) g Δt in the first step (1e-12; before the fluid
    /// reacts there is no added mass), for any footprint volume error.
    fn first_step_in_quiescent_fluid<D: Dim>() {
        let g = grid::<D>();
        let mut grav = [0.0; 3];
        grav[D::N - 1] = -10.0;
        for (rho_s, sign) in [(1.0, 0.0), (3.0, -1.0), (0.5, 1.0)] {
            let mut u = field(&g, |_, _| 0.0);
            let mut sys = ParticleSystem::new(vec![ball::<D>(0, [1.0, 1.0, 1.0], 0.3, rho_s, Motion::Free)]);
            on_volume_fraction(&mut sys); // the exact first step of the φ-footprint's mass treatment
            project(&mut sys, &g, &Boundaries::closed(), &mut u, grav, 1e-3, 1e-3);
            let v = sys.particles[0].velocity[D::N - 1];
            let expect = (rho_s - 1.0) / rho_s * -10.0 * 1e-3;
            if sign == 0.0 {
                assert!(D::norm(sys.particles[0].velocity) == 0.0);
            } else {
                assert!(v * sign > 0.0);
                assert!((v / expect - 1.0).abs() < 1e-12, "{v} vs {expect}");
            }
        }
    }

    /// Two slightly overlapping particles (as soft collisions leave them) moving apart share
    /// faces with Σφ > 1; there Σφ is scaled to 1 and u stays a convex combination of ũ and the
    /// two rigid velocities. (Merely touching balls never give Σφ > 1 with the ramp kernel:
    /// φ₁ + φ₂ per sample is 1 − (d₁ + d₂)/(h/s) ≤ 1 by the triangle inequality.) Results are bit-identical with 1
    /// and 2 threads.
    fn touching_and_deterministic<D: Dim>() {
        let g = grid::<D>();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut u = field(&g, |a, x| (5.0 * x[0]).sin() + a as f64 * (3.0 * x[1]).cos());
                let mut m = PrescribedMotion::default();
                m.velocity[0] = -1.0;
                let mut m2 = PrescribedMotion::default();
                m2.velocity[0] = 1.0;
                let ps = vec![
                    ball::<D>(0, [0.74, 1.0, 1.0], 0.3, 2.0, Motion::Prescribed(m)),
                    ball::<D>(1, [1.26, 1.0, 1.0], 0.3, 2.0, Motion::Prescribed(m2)),
                    ball::<D>(2, [1.0, 1.6, 1.0], 0.25, 2.0, Motion::Free),
                ];
                let mut sys = ParticleSystem::new(ps);
                on_volume_fraction(&mut sys); // Σφ > 1 on shared faces is the volume fraction's
                let info = project(&mut sys, &g, &Boundaries::closed(), &mut u, [0.0; 3], 1e-3, 1e-3);
                (u, info, sys.particles[2].velocity)
            })
        };
        let (u1, i1, v1) = run(1);
        let (u2, i2, v2) = run(2);
        assert!(i1.max_fraction_sum > 1.0, "footprints should share faces: {}", i1.max_fraction_sum);
        assert_eq!(u1, u2);
        assert_eq!(i1, i2);
        assert_eq!(v1, v2);
        // x-velocities on the x faces lie in [min(ũ, −1), max(ũ, 1)].
        for (x, _) in u1[0].iter().zip(0..) {
            assert!(x.abs() <= 2.0 + 1e-12);
        }
    }

    /// The history header has the documented columns and one row per particle follows.
    fn history_columns<D: Dim>() {
        let sys = ParticleSystem::new(vec![ball::<D>(0, [1.0; 3], 0.3, 2.0, Motion::Fixed)]);
        let h = ParticleSystem::<D>::history_header();
        let expect = if D::N == 2 {
            "time,id,x,y,vx,vy,wz,fx,fy,tz"
        } else {
            "time,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz,tx,ty,tz"
        };
        assert_eq!(h, expect);
        let mut out = Vec::new();
        sys.write_history(&mut out, 0.5).unwrap();
        let s = String::from_utf8(out).unwrap();
        assert_eq!(s.lines().count(), 1);
        assert_eq!(s.trim().split(',').count(), expect.split(',').count());
        let d = serde_json::to_string(&sys.diagnostics()).unwrap();
        assert!(d.contains("max_particle_reynolds"));
    }

    /// A particle straddling a periodic boundary is treated like one in the middle: the
    /// rigid-field identity holds and the periodic duplicate faces agree.
    fn periodic_wrap<D: Dim>() {
        let g = grid::<D>();
        let bcs = Boundaries::periodic();
        let c = [0.02, 1.95, 1.0];
        let mut u = field(&g, |a, _| [0.3, -0.1, 0.2][a]);
        let mut sys = ParticleSystem::new(vec![ball::<D>(0, c, 0.4, 1.0, Motion::Free)]);
        sys.particles[0].velocity = D::from_slice(&[0.3, -0.1, 0.2][..D::N]);
        project(&mut sys, &g, &bcs, &mut u, [0.0; 3], 1e-3, 1e-3);
        for a in 0..D::N {
            assert!((sys.particles[0].velocity[a] - [0.3, -0.1, 0.2][a]).abs() < 1e-12);
        }
        // Move it across the boundary: position wraps into the box.
        let mut m = PrescribedMotion::default();
        m.velocity[0] = -10.0;
        sys.particles[0].motion = Motion::Prescribed(m);
        sys.particles[0].velocity[0] = -10.0;
        let x0 = sys.particles[0].position[0];
        project(&mut sys, &g, &bcs, &mut u, [0.0; 3], 1e-2, 1e-2);
        assert!((sys.particles[0].position[0] - (2.0 + x0 - 0.1)).abs() < 1e-12);
        for a in 0..D::N {
            let fd = g.face_dims(a);
            for k in 0..fd[2] {
                for j in 0..fd[1] {
                    for i in 0..fd[0] {
                        let c = [i, j, k];
                        if c[a] == g.n[a] {
                            let mut c0 = c;
                            c0[a] = 0;
                            assert_eq!(u[a][MacGrid::<D>::idx(fd, c[0], c[1], c[2])], u[a][MacGrid::<D>::idx(fd, c0[0], c0[1], c0[2])]);
                        }
                    }
                }
            }
        }
    }

    /// The cell solid fraction sums to the ball volume (2e-3) and is 1 at the centre.
    fn solid_fraction_volume<D: Dim>() {
        let g = grid::<D>();
        for bcs in [Boundaries::closed(), Boundaries::periodic()] {
            let sys = ParticleSystem::new(vec![ball::<D>(0, [1.01, 0.98, 1.03], 0.5, 2.0, Motion::Fixed)]);
            let phi = sys.solid_fraction(&g, &bcs);
            let v: f64 = phi.iter().sum::<f64>() * g.cell_volume();
            assert!((v / D::ball_volume(0.5) - 1.0).abs() < 2e-3, "{v}");
            assert_eq!(phi[MacGrid::<D>::idx(g.cell_dims(), 10, 10, if D::N == 3 { 10 } else { 0 })], 1.0);
        }
    }

    macro_rules! both {
        ($name:ident, $f:ident) => {
            mod $name {
                use super::*;
                #[test]
                fn d2() {
                    $f::<D2>();
                }
                #[test]
                fn d3() {
                    $f::<D3>();
                }
            }
        };
    }
    both!(rigid_field, rigid_field_is_kept);
    both!(momentum, momentum_is_exchanged);
    both!(quiescent, first_step_in_quiescent_fluid);
    both!(touching, touching_and_deterministic);
    both!(history, history_columns);
    both!(periodic, periodic_wrap);
    both!(solid_fraction, solid_fraction_volume);
}

