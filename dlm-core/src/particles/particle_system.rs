//! The set of particles and the DLM/FD step (rigid projection; equations in the module doc of
//! `particles`).

use super::footprint::{DEFAULT_SAMPLES, FaceWeight, Interp, ball_footprint, interpolated_faces};
use super::lubrication::Resistance;
use super::particle::{Motion, Particle, rotate};
use crate::fluid::{FluidParams, Forcing, VelocityField};
use crate::grid::{Boundaries, MacGrid};
use dem_collisions::{Angular, Dim};
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

type Mat6 = SMatrix<f64, 6, 6>;
type Vec6 = SVector<f64, 6>;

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

/// Final state of one particle, for summary.json.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParticleState {
    /// Id.
    pub id: usize,
    /// Centre (D components).
    pub position: Vec<f64>,
    /// Velocity (D components).
    pub velocity: Vec<f64>,
    /// Angular velocity (1 component in 2D, 3 in 3D).
    pub angular_velocity: Vec<f64>,
    /// Largest speed |V| at the end of a step over the run.
    pub max_speed: f64,
    /// Simulated time at which `max_speed` was reached.
    pub time_of_max_speed: f64,
}

/// Particle diagnostics for summary.json.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParticleDiagnostics {
    /// Number of particles.
    pub count: usize,
    /// Largest particle Reynolds number |V| d/ν seen over the run.
    pub max_particle_reynolds: f64,
    /// Largest constraint residual seen over the run (see [`DlmInfo::constraint_residual`]).
    pub max_constraint_residual: f64,
    /// DLM steps taken.
    pub steps: usize,
    /// Each particle's final state.
    pub particles: Vec<ParticleState>,
}

/// Rigid particles coupled to the fluid by the DLM/FD constraint.
#[derive(Clone, Debug)]
pub struct ParticleSystem<D: Dim> {
    /// The particles, in id order.
    pub particles: Vec<Particle<D>>,
    /// Sub-cell samples per axis of the footprint (see `footprint`).
    pub samples: usize,
    external: Vec<(D::Vector, D::AngVector)>,
    resistance: Vec<Resistance<D>>,
    /// Apply the incremental (lagged-multiplier) scheme when the fluid took the forcing from
    /// [`Self::fluid_forcing`] (see the module doc). Default true.
    pub incremental: bool,
    /// Footprint radius R − `retraction`·h (see the module doc; default
    /// [`default_retraction`] of the dimension).
    pub retraction: f64,
    /// Faces with a solid fraction below this are left out of the constraint (default
    /// [`DEFAULT_MIN_FRACTION`]).
    pub min_fraction: f64,
    /// Surface treatment (default [`SurfaceTreatment::VolumeFraction`]).
    pub boundary: SurfaceTreatment,
    fraction_sum: [Vec<f64>; 3],
    footprints: Vec<Vec<FaceWeight>>,
    /// With [`SurfaceTreatment::Interpolated`]: the interpolation of each footprint face,
    /// aligned with `footprints` (empty lists otherwise).
    interps: Vec<Vec<Interp>>,
    /// Raw footprints (before the `min_fraction` cut) drawn by [`Self::impose_rigid_velocity`]
    /// at the particles' positions, taken by the next [`Self::project`] when nothing moved in
    /// between (its keys match bitwise), so the footprint is drawn once per step.
    footprint_cache: Vec<Option<(FootprintKey, Vec<FaceWeight>)>>,
    lagged: Vec<Vec<LagFace>>,
    /// Emptied lists of the step before, reused for the next multiplier.
    lag_spare: Vec<Vec<LagFace>>,
    lag_applied: bool,
    last_fluid_density: f64,
    max_re: f64,
    max_residual: f64,
    steps: usize,
    /// Per particle: (largest |V| after a step, time it was reached).
    max_speed: Vec<(f64, f64)>,
}

/// One face of a particle's multiplier from the previous step.
#[derive(Copy, Clone, Debug)]
struct LagFace {
    axis: usize,
    idx: usize,
    mirror: usize,
    /// Lever arm from the particle's *current* centre.
    r: [f64; 3],
    /// Multiplier λ (force per volume on the fluid).
    lambda: f64,
}

/// Everything a footprint depends on, bitwise: the ball, the samples, the grid and which faces
/// are periodic or Dirichlet.
#[derive(Clone, Debug, PartialEq)]
struct FootprintKey {
    center: [u64; 3],
    radius: u64,
    samples: usize,
    grid: ([usize; 3], u64, [u64; 3]),
    faces: [(bool, bool, bool); 3],
}

impl FootprintKey {
    fn new<D: Dim>(grid: &MacGrid<D>, bcs: &Boundaries, center: [f64; 3], radius: f64, samples: usize) -> Self {
        let faces = std::array::from_fn(|a| (bcs.is_periodic(a), bcs.faces[a][0].is_dirichlet(), bcs.faces[a][1].is_dirichlet()));
        Self {
            center: center.map(f64::to_bits),
            radius: radius.to_bits(),
            samples,
            grid: (grid.n, grid.h.to_bits(), grid.origin.map(f64::to_bits)),
            faces,
        }
    }
}

/// How the constraint treats the faces at a particle's surface (scene key `particles.boundary`).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceTreatment {
    /// The footprint is the smooth solid fraction φ of the ball of radius R − retraction·h, and
    /// each face is moved by φ towards the rigid motion (see the module doc). At steady state
    /// every footprint face is rigid, so the effective body is a set of whole faces.
    #[default]
    VolumeFraction,
    /// Sharp interface: faces inside the ball are rigid and the first faces outside are set by
    /// linear interpolation between the surface and the next face outward
    /// ([`super::footprint::interpolated_faces`]); no retraction, no calibration, and a steady
    /// state that moves smoothly with the particle's position within its cell. Validated for
    /// fixed and prescribed bodies; experimental for free ones (module doc).
    Interpolated,
}

/// Default footprint retraction of disks (2D), in cells. With the incremental scheme every face
/// in the footprint ends up rigid at steady state, and the outermost such faces lie outside the
/// footprint radius, so the footprint is drawn at R − retraction·h to put the effective no-slip
/// surface near R. The value is a calibration, not a derivation (as is the retraction of the
/// forcing points in Breugem, J. Comput. Phys. 231 (2012)): 0.15 puts the drag averaged over 8
/// sub-cell positions within 0.6 % of Sangani & Acrivos for square cylinder arrays φ = 0.1, 0.3,
/// 0.4 at d ≈ 16 h, where 0.2 gave −1.1, −3.3, −3.5 % (docs/accuracy.md). Scene key
/// `particles.retraction`.
pub const DEFAULT_RETRACTION_2D: f64 = 0.15;

/// Default footprint retraction of spheres (3D), in cells; see [`DEFAULT_RETRACTION_2D`]. The
/// sphere arrays need more retraction than the cylinder arrays (their whole-face footprint acts
/// farther out), so the 3D value is fitted on its own, on the 8-position mean drag of Zick & Homsy's simple cubic arrays at d ≈ 16 h:
/// 0.175 gives +0.7, +1.2 and −0.3 % (φ = 0.064, 0.216, 0.45), where 0.15 (the 2D value, the 3D
/// default before session 8) gave +1.5, +2.4 and +1.5 % and 0.2 gave −0.6 % (φ = 0.216) and
/// −2.9 % (φ = 0.45) (docs/accuracy.md).
pub const DEFAULT_RETRACTION_3D: f64 = 0.175;

/// The default footprint retraction for `dim` = 2 (disks) or 3 (spheres), in cells.
pub const fn default_retraction(dim: usize) -> f64 {
    if dim == 3 { DEFAULT_RETRACTION_3D } else { DEFAULT_RETRACTION_2D }
}

/// Default smallest solid fraction a face needs to take part in the constraint. With the
/// incremental scheme the multiplier of a face converges like (1 − φ)^steps, so faces with tiny
/// φ would take ~1/φ steps to settle; cutting them at 0.05 bounds that to ~100 steps at the price
/// of a 5 %-of-one-face jump when a face enters the footprint.
pub const DEFAULT_MIN_FRACTION: f64 = 0.05;

/// Per-particle result of the solve phase.
struct Solved<D: Dim> {
    q: Vec6,
    force_lambda: D::Vector,
    torque_lambda: D::AngVector,
    force: D::Vector,
    torque: D::AngVector,
}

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
            retraction: default_retraction(D::N),
            min_fraction: DEFAULT_MIN_FRACTION,
            boundary: SurfaceTreatment::default(),
            fraction_sum: [Vec::new(), Vec::new(), Vec::new()],
            footprints: Vec::new(),
            interps: Vec::new(),
            footprint_cache: Vec::new(),
            lagged: vec![Vec::new(); n],
            lag_spare: Vec::new(),
            lag_applied: false,
            last_fluid_density: 0.0,
            max_re: 0.0,
            max_residual: 0.0,
            steps: 0,
            max_speed: vec![(0.0, 0.0); n],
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

    /// Number of angular components: 1 (2D, z) or 3.
    const NA: usize = if D::N == 2 { 1 } else { 3 };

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

    /// The ball the raw footprint of a particle of radius `radius` is drawn on, and its samples:
    /// R − retraction·h with [`Self::samples`] for the volume fraction; R + h with one sample
    /// (only the listing matters) for the interpolated surface.
    fn draw_ball(&self, radius: f64, h: f64) -> (f64, usize) {
        match self.boundary {
            SurfaceTreatment::VolumeFraction => (radius - self.retraction * h, self.samples),
            SurfaceTreatment::Interpolated => (radius + h, 1),
        }
    }

    /// The footprints of the last DLM step (per particle, faces with their scaled fractions).
    pub fn footprints(&self) -> &[Vec<FaceWeight>] {
        &self.footprints
    }

    /// The DLM/FD step, called by the simulation loop right after each `NavierStokes::step`:
    /// `vel` holds ũ (the fluid's velocity at the new time) on entry and the constrained
    /// velocity on exit; particles advance from tⁿ to `time` = tⁿ⁺¹ = tⁿ + `dt` (prescribed
    /// motions are evaluated at `time`). `gravity` acts on the particles' excess mass only
    /// (the fluid's ρf g is in the reduced pressure). External (collision) forces set by
    /// [`Self::set_external_forces`] are applied and then cleared.
    ///
    /// The loop, per step:
    /// ```text
    /// ns.forcing = particles.fluid_forcing(&ns.grid);   // λⁿ as a body force (incremental scheme)
    /// ns.step(dt)?;
    /// particles.set_external_forces(&contacts)?;         // optional (collisions)
    /// let info = particles.dlm_step(&ns.grid, &bcs, &mut ns.vel, &ns.params, gravity, dt, ns.time)?;
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn dlm_step(
        &mut self,
        grid: &MacGrid<D>,
        bcs: &Boundaries,
        vel: &mut VelocityField,
        fluid: &FluidParams,
        gravity: [f64; 3],
        dt: f64,
        time: f64,
    ) -> Result<DlmInfo, ParticleError> {
        self.project(grid, bcs, &mut vel.u, fluid.density, fluid.viscosity, gravity, dt, time)
    }

    /// The previous step's multiplier as a fluid body force (acceleration λ/ρf on the faces), for
    /// the *next* `NavierStokes::step`: set `ns.forcing = particles.fluid_forcing(&grid)` right
    /// before each fluid step. Calling it tells the next [`Self::dlm_step`] that the fluid has
    /// received λⁿ·Δt, so it solves only for the increment (the incremental scheme of the module
    /// doc). Returns `None` (and the next step is the plain projection) when there is no
    /// multiplier yet or [`Self::incremental`] is off. Builds one grid-sized array per component
    /// (zero outside the footprints).
    pub fn fluid_forcing(&mut self, grid: &MacGrid<D>) -> Option<Forcing> {
        self.lag_applied = false;
        if !self.incremental || self.last_fluid_density <= 0.0 || self.lagged.iter().all(|l| l.is_empty()) {
            return None;
        }
        let mut acc: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        for a in 0..D::N {
            acc[a] = vec![0.0; grid.num_faces(a)];
        }
        let inv = 1.0 / self.last_fluid_density;
        for l in &self.lagged {
            for f in l {
                acc[f.axis][f.idx] += f.lambda * inv;
                if f.mirror != usize::MAX {
                    acc[f.axis][f.mirror] += f.lambda * inv;
                }
            }
        }
        self.lag_applied = true;
        let acc = std::sync::Arc::new(acc);
        let dims: Vec<_> = (0..3).map(|a| if a < D::N { grid.face_dims(a) } else { [1, 1, 1] }).collect();
        let (origin, h) = (grid.origin, grid.h);
        Some(std::sync::Arc::new(move |c: usize, x: [f64; 3], _t: f64| {
            let d = dims[c];
            let mut ijk = [0usize; 3];
            for b in 0..D::N {
                let off = if b == c { 0.0 } else { 0.5 };
                let i = ((x[b] - origin[b]) / h - off).round();
                if i < 0.0 || i as usize >= d[b] {
                    return 0.0;
                }
                ijk[b] = i as usize;
            }
            acc[c][MacGrid::<D>::idx(d, ijk[0], ijk[1], ijk[2])]
        }))
    }

    /// As [`Self::fluid_forcing`], as a sparse list per component of `(flat face index,
    /// acceleration λ/ρf)` for `NavierStokes::face_forcing`: the cost is proportional to the
    /// faces the particles cover, not to the grid. Returns `None` when there is nothing to apply.
    pub fn fluid_face_forcing(&mut self) -> Option<[Vec<(usize, f64)>; 3]> {
        self.lag_applied = false;
        if !self.incremental || self.last_fluid_density <= 0.0 || self.lagged.iter().all(|l| l.is_empty()) {
            return None;
        }
        let inv = 1.0 / self.last_fluid_density;
        let mut count = [0usize; 3];
        for f in self.lagged.iter().flatten() {
            count[f.axis] += if f.mirror != usize::MAX { 2 } else { 1 };
        }
        let mut out: [Vec<(usize, f64)>; 3] = count.map(Vec::with_capacity);
        for l in &self.lagged {
            for f in l {
                out[f.axis].push((f.idx, f.lambda * inv));
                if f.mirror != usize::MAX {
                    out[f.axis].push((f.mirror, f.lambda * inv));
                }
            }
        }
        self.lag_applied = true;
        Some(out)
    }

    /// The DLM/FD step on the raw face arrays `u` (component arrays as in `grid`): makes the
    /// velocity rigid in every particle and advances the particles. See [`Self::dlm_step`].
    #[allow(clippy::too_many_arguments)]
    pub fn project(
        &mut self,
        grid: &MacGrid<D>,
        bcs: &Boundaries,
        u: &mut [Vec<f64>; 3],
        fluid_density: f64,
        kinematic_viscosity: f64,
        gravity: [f64; 3],
        dt: f64,
        time: f64,
    ) -> Result<DlmInfo, ParticleError> {
        for a in 0..D::N {
            if u[a].len() != grid.num_faces(a) {
                return Err(ParticleError::VelocityLayout { axis: a, expected: grid.num_faces(a), found: u[a].len() });
            }
            if self.fraction_sum[a].len() != grid.num_faces(a) {
                self.fraction_sum[a] = vec![0.0; grid.num_faces(a)];
            }
        }
        let use_lag = self.lag_applied && self.incremental;
        self.lag_applied = false;
        // Phase 1 (parallel over particles): footprints at the current positions Gⁿ (taken
        // from the cache when `impose_rigid_velocity` drew them at exactly these positions).
        let mut cache = std::mem::take(&mut self.footprint_cache);
        cache.resize_with(self.particles.len(), || None);
        let min_fraction = self.min_fraction;
        let this = &*self;
        let (mut fps, interps): (Vec<Vec<FaceWeight>>, Vec<Vec<Interp>>) = self
            .particles
            .par_iter()
            .zip(cache.into_par_iter())
            .map(|(p, cached)| {
                let center = p.position_xyz();
                let (radius, samples) = this.draw_ball(p.radius, grid.h);
                let mut fp = match cached {
                    Some((key, fp)) if key == FootprintKey::new(grid, bcs, center, radius, samples) => fp,
                    _ => ball_footprint(grid, bcs, center, radius, samples),
                };
                match this.boundary {
                    SurfaceTreatment::VolumeFraction => {
                        fp.retain(|f| f.phi >= min_fraction);
                        (fp, Vec::new())
                    }
                    SurfaceTreatment::Interpolated => interpolated_faces(grid, bcs, &fp, p.radius),
                }
            })
            .unzip();
        // Phase 2 (sequential, O(footprint)): faces shared by several footprints are scaled so
        // that Σ_p φ_p ≤ 1, which keeps u a convex combination of ũ and the rigid velocities.
        // Only footprints of particles with a neighbour closer than R_i + R_j + 2h can share a
        // face (a face with φ > 0 lies within R + h of its centre); the others have Σ φ = φ.
        let crowded = self.crowded(grid, bcs);
        let mut max_sum: f64 = fps
            .par_iter()
            .zip(crowded.par_iter())
            .filter(|(_, c)| !**c)
            .map(|(fp, _)| fp.iter().fold(0.0f64, |m, f| m.max(f.phi)))
            .reduce(|| 0.0, f64::max);
        for (fp, _) in fps.iter().zip(&crowded).filter(|(_, c)| **c) {
            for f in fp {
                self.fraction_sum[f.axis][f.idx] += f.phi;
            }
        }
        let sums = &self.fraction_sum;
        max_sum = fps
            .par_iter_mut()
            .zip(crowded.par_iter())
            .filter(|(_, c)| **c)
            .map(|(fp, _)| {
                let mut m: f64 = 0.0;
                for f in fp.iter_mut() {
                    let s = sums[f.axis][f.idx];
                    m = m.max(s);
                    if s > 1.0 {
                        f.phi /= s;
                    }
                }
                m
            })
            .reduce(|| max_sum, f64::max);
        for (fp, _) in fps.iter().zip(&crowded).filter(|(_, c)| **c) {
            for f in fp {
                self.fraction_sum[f.axis][f.idx] = 0.0;
            }
        }
        // Phase 3 (parallel over particles): eliminate the rigid motion per particle.
        let dv = grid.cell_volume();
        let rho_f = fluid_density;
        let uref: &[Vec<f64>; 3] = u;
        // Generalised force of the lagged multiplier the fluid already received (Q_prev = Σ h^D Jᵀλⁿ).
        let q_prev: Vec<Vec6> = self
            .lagged
            .par_iter()
            .map(|l| {
                // (Lists are empty for particles the lag does not apply to.)
                let mut q = Vec6::zeros();
                if use_lag {
                    for f in l {
                        let fw = FaceWeight { axis: f.axis, idx: f.idx, mirror: f.mirror, phi: 1.0, r: f.r };
                        q += jacobian_row::<D>(&fw) * (f.lambda * dv);
                    }
                }
                q
            })
            .collect();
        let solved: Vec<Result<Solved<D>, ParticleError>> = self
            .particles
            .par_iter()
            .zip(fps.par_iter().zip(interps.par_iter()))
            .zip(self.external.par_iter().zip(q_prev.par_iter()))
            .zip(self.resistance.par_iter())
            .map(|(((p, (fp, it)), (ext, qp)), res)| Self::solve_one(p, fp, it, uref, ext, res, qp, rho_f, gravity, dv, dt, time))
            .collect();
        let solved: Vec<Solved<D>> = solved.into_iter().collect::<Result<_, _>>()?;
        // Phase 4 (sequential, fixed order): u_f ← ũ_f + Σ_p φ_p (U_p(x_f) − ũ_f). All increments
        // are taken against ũ, so the order of particles does not matter beyond rounding, and
        // the fixed order makes it reproducible.
        // The rigidity residual is taken on the faces wholly inside one particle (φ = 1 after
        // the scaling, so no other particle adds to them): there u = ũ + (U − ũ) exactly as the
        // scatter below forms it.
        let (increments, residuals): (Vec<Vec<f64>>, Vec<f64>) = fps
            .par_iter()
            .zip(solved.par_iter().zip(interps.par_iter()))
            .map(|(fp, (s, it))| {
                let mut res: f64 = 0.0;
                let inc = fp
                    .iter()
                    .enumerate()
                    .map(|(k, f)| {
                        let (rigid, ut) = (target_at::<D>(&s.q, f, it.get(k), uref), uref[f.axis][f.idx]);
                        let d = f.phi * (rigid - ut);
                        if f.phi >= 1.0 {
                            res = res.max((ut + d - rigid).abs());
                        }
                        d
                    })
                    .collect();
                (inc, res)
            })
            .unzip();
        let residual = residuals.iter().fold(0.0f64, |m, r| m.max(*r));
        let mut faces = 0;
        for (fp, inc) in fps.iter().zip(&increments) {
            faces += fp.len();
            for (f, d) in fp.iter().zip(inc) {
                u[f.axis][f.idx] += d;
            }
        }
        if (0..D::N).any(|a| bcs.is_periodic(a)) {
            for fp in &fps {
                for f in fp {
                    if f.mirror != usize::MAX {
                        u[f.axis][f.mirror] = u[f.axis][f.idx];
                    }
                }
            }
        }
        // The multiplier for the next step: λⁿ⁺¹_f = λⁿ_f (same particle, same face) + ρf φ (U − ũ)/Δt
        // on the current footprint; faces that left the footprint drop out.
        // Each particle's old λ on a face of its new footprint, found by a binary search of
        // its old list sorted by (axis, face) (already sorted unless it wraps a periodic axis),
        // in parallel over particles.
        let incremental = self.incremental;
        // The lists of the step before last are reused as buffers (no fresh pages each step).
        let mut spare = std::mem::take(&mut self.lag_spare);
        spare.resize_with(self.particles.len(), Vec::new);
        let mut new_lag: Vec<Vec<LagFace>> = fps
            .par_iter()
            .zip(increments.par_iter())
            .zip(self.lagged.par_iter().zip(self.particles.par_iter()))
            .zip(spare.into_par_iter())
            .map(|(((fp, inc), (old, p)), mut out)| {
                out.clear();
                // Light free particles (ρs < ρf) keep the plain projection: with the lagged
                // multiplier their explicit share of λⁿ feeds back and grows (measured: a disk of
                // ρs/ρf = 0.5 diverges), while the plain projection is stable for every ρs > 0.
                if !incremental || (p.motion.is_free() && p.density < rho_f) {
                    return Vec::new();
                }
                let old: &[LagFace] = if use_lag { old } else { &[] };
                let lag = |f: &FaceWeight, d: f64, lam_old: f64| LagFace { axis: f.axis, idx: f.idx, mirror: f.mirror, r: f.r, lambda: lam_old + rho_f * d / dt };
                if old.is_sorted_by_key(|f| (f.axis, f.idx)) && fp.is_sorted_by_key(|f| (f.axis, f.idx)) {
                    // Both lists sorted by (axis, face): one merge pass.
                    let mut k = 0;
                    out.extend(fp.iter().zip(inc).map(|(f, d)| {
                        let key = (f.axis, f.idx);
                        while k < old.len() && (old[k].axis, old[k].idx) < key {
                            k += 1;
                        }
                        let lam_old = if k < old.len() && (old[k].axis, old[k].idx) == key { old[k].lambda } else { 0.0 };
                        lag(f, *d, lam_old)
                    }));
                    return out;
                }
                let mut keys: Vec<((usize, usize), f64)> = old.iter().map(|f| ((f.axis, f.idx), f.lambda)).collect();
                if !keys.is_sorted_by_key(|k| k.0) {
                    keys.sort_unstable_by_key(|k| k.0);
                }
                out.extend(fp.iter().zip(inc).map(|(f, d)| {
                    let lam_old = keys.binary_search_by_key(&(f.axis, f.idx), |k| k.0).map_or(0.0, |i| keys[i].1);
                    lag(f, *d, lam_old)
                }));
                out
            })
            .collect();
        // Phase 5: particle states.
        let nu = kinematic_viscosity;
        let mut max_re: f64 = 0.0;
        for ((p, s), lag) in self.particles.iter_mut().zip(&solved).zip(new_lag.iter_mut()) {
            let v_old = p.velocity;
            let w_old = p.angular_velocity;
            let (v, w) = split::<D>(&s.q);
            p.velocity = v;
            p.angular_velocity = w;
            p.force_lambda = s.force_lambda;
            p.torque_lambda = s.torque_lambda;
            p.force = s.force;
            p.torque = s.torque;
            let shift = (v_old + v) * (0.5 * dt);
            p.position += shift;
            for f in lag.iter_mut() {
                for a in 0..D::N {
                    f.r[a] -= shift[a];
                }
            }
            p.orientation = rotate::<D>(p.orientation, (w_old + w) * 0.5, dt);
            for a in 0..D::N {
                if !p.position[a].is_finite() || !p.velocity[a].is_finite() {
                    return Err(ParticleError::NonFinite { id: p.id });
                }
                let lo = grid.origin[a];
                let l = grid.length(a);
                if bcs.is_periodic(a) {
                    p.position[a] = lo + (p.position[a] - lo).rem_euclid(l);
                } else if p.position[a] < lo || p.position[a] > lo + l {
                    return Err(ParticleError::ParticleLeftDomain {
                        id: p.id,
                        position: (0..D::N).map(|b| p.position[b]).collect(),
                    });
                }
            }
            if nu > 0.0 {
                max_re = max_re.max(D::norm(p.velocity) * p.diameter() / nu);
            }
        }
        for e in &mut self.external {
            *e = (D::zero(), D::AngVector::default());
        }
        for r in &mut self.resistance {
            *r = Resistance::default();
        }
        self.footprints = fps;
        self.interps = interps;
        self.lag_spare = std::mem::replace(&mut self.lagged, new_lag);
        self.last_fluid_density = rho_f;
        self.max_re = self.max_re.max(max_re);
        self.max_residual = self.max_residual.max(residual);
        self.steps += 1;
        self.observe_speeds(time);
        Ok(DlmInfo {
            iterations: 1,
            constraint_residual: residual,
            faces,
            max_fraction_sum: max_sum,
            max_particle_reynolds: max_re,
        })
    }

    /// Rigid projection of one particle: build A = Σ_f φ_f h^D J_fᵀJ_f and b = Σ_f φ_f h^D J_fᵀ ũ_f,
    /// solve `[(1 − ρf/ρs)𝕄 + ρf A] q = (1 − ρf/ρs)𝕄(qⁿ + g̃Δt) + Q_ext Δt + ρf b` for a free
    /// particle (q given otherwise), and return the multiplier's force `−(ρf/Δt)(A q − b)`.
    #[allow(clippy::too_many_arguments)]
    fn solve_one(
        p: &Particle<D>,
        fp: &[FaceWeight],
        interp: &[Interp],
        u: &[Vec<f64>; 3],
        ext: &(D::Vector, D::AngVector),
        res: &Resistance<D>,
        q_prev: &Vec6,
        rho_f: f64,
        gravity: [f64; 3],
        dv: f64,
        dt: f64,
        time: f64,
    ) -> Result<Solved<D>, ParticleError> {
        let nq = D::N + Self::NA;
        let mut a_mat = Mat6::zeros();
        let mut b = Vec6::zeros();
        for (k, f) in fp.iter().enumerate() {
            let j = jacobian_row::<D>(f);
            let w = f.phi * dv;
            // The constraint's rigid part J' q and its fluid part: J' = J_f, ũ_f for a plain face;
            // J' = J_f − c J_nb, ũ_f − c ũ_nb for an interpolated one (the target is J' q + c ũ_nb).
            let (mut jp, mut uf) = (j, u[f.axis][f.idx]);
            if let Some(it) = interp.get(k) {
                for (c, nb, r_nb) in it.terms() {
                    jp -= jacobian_row::<D>(&neighbour(f, nb, r_nb)) * c;
                    uf -= c * u[f.axis][nb];
                }
            }
            for r in 0..nq {
                if j[r] == 0.0 {
                    continue;
                }
                b[r] += w * j[r] * uf;
                for c in 0..nq {
                    a_mat[(r, c)] += w * j[r] * jp[c];
                }
            }
        }
        let q = match &p.motion {
            Motion::Fixed => Vec6::zeros(),
            Motion::Prescribed(m) => {
                let (v, w) = m.at::<D>(time);
                join::<D>(v, w)
            }
            Motion::Free => {
                // Eq. (30) with the particle's excess inertia taken over the *discrete* fictitious
                // fluid, 𝕄 − ρf A (so particle + footprint fluid carry exactly 𝕄), and the
                // analytic excess weight (ρs − ρf)|P| g (see the module doc):
                // 𝕄 q = (𝕄 − ρf A) qⁿ + (ρs − ρf)|P| g̃ Δt + (Q_ext − Q_prev) Δt + ρf b.
                let qn = join::<D>(p.velocity, p.angular_velocity);
                let qext = join::<D>(ext.0, ext.1);
                let mut lhs = Mat6::zeros();
                let mut rhs = b * rho_f - a_mat * qn * rho_f + (qext - q_prev) * dt;
                for r in 0..nq {
                    let (m, g) = if r < D::N { (p.mass(), gravity[r]) } else { (p.inertia(), 0.0) };
                    lhs[(r, r)] = m;
                    rhs[r] += m * qn[r] + (p.density - rho_f) * p.volume() * g * dt;
                }
                // Lubrication, implicit: F = f − C V.
                for r in 0..D::N {
                    for c in 0..D::N {
                        lhs[(r, c)] += res.matrix[r][c] * dt;
                    }
                    rhs[r] += res.force[r] * dt;
                }
                // Unused rows (beyond nq) stay an identity so the 6×6 solve is regular.
                for r in nq..6 {
                    lhs[(r, r)] = 1.0;
                    rhs[r] = 0.0;
                }
                let Some(ch) = lhs.cholesky() else {
                    return Err(ParticleError::DegenerateFootprint { id: p.id });
                };
                ch.solve(&rhs)
            }
        };
        let fl = (a_mat * q - b) * (-rho_f / dt) - q_prev;
        let (force_lambda, torque_lambda) = split::<D>(&fl);
        // Hydrodynamic force: F_λ + ρf (|P|, I/ρs) (q − qⁿ)/Δt (the fictitious fluid's inertia
        // inside P, eq. 30).
        let qn = join::<D>(p.velocity, p.angular_velocity);
        let mut inner = Vec6::zeros();
        for r in 0..nq {
            let m = if r < D::N { p.volume() } else { D::ball_inertia_per_density(p.radius) };
            inner[r] = rho_f * m * (q[r] - qn[r]) / dt;
        }
        let (force, torque) = split::<D>(&(fl + inner));
        Ok(Solved { q, force_lambda, torque_lambda, force, torque })
    }

    /// Replace the motion the last [`Self::dlm_step`] gave the particles by the motion they
    /// actually took (for example after contact sub-steps re-integrated them from the same
    /// start), and make the fluid and the lagged multiplier agree with it.
    ///
    /// `actual[i]` is particle i's (position, velocity, angular velocity) at the end of the step;
    /// `start_positions[i]` its centre Gⁿ at the start. On the step's footprint (drawn at Gⁿ, the
    /// one the DLM step constrained) every face gets `u_f += φ_f (U_act(x_f) − U_dlm(x_f))`, so
    /// `u_f = ũ_f + Σ_p φ_p (U_p,act − ũ_f)` exactly as if the DLM step had produced the actual
    /// motion, and the multiplier kept for the next step gets the same increment,
    /// `λ_f += ρf φ_f (U_act − U_dlm)/Δt`: λⁿ⁺¹ = λⁿ + ρf φ (U_act − ũ)/Δt. The lagged lever arms
    /// are re-based on the actual centre.
    ///
    /// Why the multiplier matters: a particle held up by contacts "falls" for one Δt in every
    /// DLM step (which runs without the contact force) and is then put back by the contacts. If
    /// λ kept the trial fall, it would grow each step until the fluid inside the footprint is
    /// driven down at the trial speed in every fluid step, and the pressure that resists that
    /// forcing in a dense bed pushes the particles up (measured: about a third of a resting
    /// bed's excess weight, and a jitter of 0.3 cm/s in scenes/stability/resting-bed.toml).
    pub fn apply_actual_motion(
        &mut self,
        grid: &MacGrid<D>,
        bcs: &Boundaries,
        u: &mut [Vec<f64>; 3],
        start_positions: &[D::Vector],
        actual: &[(D::Vector, D::Vector, D::AngVector)],
        dt: f64,
    ) -> Result<(), ParticleError> {
        let n = self.particles.len();
        if actual.len() != n || start_positions.len() != n {
            return Err(ParticleError::ExternalForceCount { expected: n, found: actual.len().min(start_positions.len()) });
        }
        if self.footprints.len() != n {
            // No DLM step yet: nothing to correct but the state.
            for (p, a) in self.particles.iter_mut().zip(actual) {
                (p.position, p.velocity, p.angular_velocity) = *a;
            }
            return Ok(());
        }
        let rho_f = self.last_fluid_density;
        let periodic: Vec<bool> = (0..D::N).map(|a| bcs.is_periodic(a)).collect();
        let lengths: Vec<f64> = (0..D::N).map(|a| grid.length(a)).collect();
        // Per particle (parallel): the velocity change on each footprint face.
        // (Interpolated faces: the target J'q + c ũ_nb changes by J'(q_act − q_dlm).)
        let no_interp = Vec::new();
        let changes: Vec<Vec<f64>> = self
            .particles
            .par_iter()
            .enumerate()
            .zip(self.footprints.par_iter())
            .zip(actual.par_iter())
            .map(|(((i, p), fp), a)| {
                let q_dlm = join::<D>(p.velocity, p.angular_velocity);
                let q_act = join::<D>(a.1, a.2);
                if q_dlm == q_act {
                    return Vec::new();
                }
                let dq = q_act - q_dlm;
                let it = self.interps.get(i).unwrap_or(&no_interp);
                fp.iter()
                    .enumerate()
                    .map(|(k, f)| {
                        let mut d = rigid_at::<D>(&dq, f);
                        if let Some(it) = it.get(k) {
                            for (c, nb, r_nb) in it.terms() {
                                d -= c * rigid_at::<D>(&dq, &neighbour(f, nb, r_nb));
                            }
                        }
                        f.phi * d
                    })
                    .collect()
            })
            .collect();
        // Scatter in the fixed particle order (reproducible), then the periodic duplicates.
        for (fp, ch) in self.footprints.iter().zip(&changes) {
            for (f, d) in fp.iter().zip(ch) {
                u[f.axis][f.idx] += d;
            }
        }
        if periodic.iter().any(|p| *p) {
            for (fp, ch) in self.footprints.iter().zip(&changes) {
                if ch.is_empty() {
                    continue;
                }
                for f in fp {
                    if f.mirror != usize::MAX {
                        u[f.axis][f.mirror] = u[f.axis][f.idx];
                    }
                }
            }
        }
        // The lagged multiplier (same faces, same order as the footprint when kept) and its
        // lever arms, from the actual centre: r = x_f − Gⁿ⁺¹ = (x_f − Gⁿ) − (Gⁿ⁺¹ − Gⁿ).
        self.lagged
            .par_iter_mut()
            .zip(self.footprints.par_iter())
            .zip(changes.par_iter().zip(start_positions.par_iter().zip(actual.par_iter())))
            .for_each(|((lag, fp), (ch, (g0, a)))| {
                if lag.len() != fp.len() {
                    return;
                }
                let mut shift = [0.0; 3];
                for b in 0..D::N {
                    let mut s = a.0[b] - g0[b];
                    if periodic[b] {
                        s -= lengths[b] * (s / lengths[b]).round();
                    }
                    shift[b] = s;
                }
                for (k, (l, f)) in lag.iter_mut().zip(fp).enumerate() {
                    if let Some(d) = ch.get(k) {
                        l.lambda += rho_f * d / dt;
                    }
                    for b in 0..D::N {
                        l.r[b] = f.r[b] - shift[b];
                    }
                }
            });
        for (p, a) in self.particles.iter_mut().zip(actual) {
            (p.position, p.velocity, p.angular_velocity) = *a;
        }
        Ok(())
    }

    /// Initial condition of the seed's eq. (27): set `u = (1 − φ) u + φ (V + ω × r)` in every
    /// footprint with the particles' *current* velocities, without touching the particles (call
    /// once before the first step when particles start moving, then re-project the fluid).
    ///
    /// The footprints are drawn in parallel and applied in particle order (so the result does
    /// not depend on the thread count), and kept for the next [`Self::project`], which needs
    /// them at the same positions.
    pub fn impose_rigid_velocity(&mut self, grid: &MacGrid<D>, bcs: &Boundaries, u: &mut [Vec<f64>; 3]) {
        let this = &*self;
        let cache: Vec<_> = self
            .particles
            .par_iter()
            .map(|p| {
                let center = p.position_xyz();
                let (radius, samples) = this.draw_ball(p.radius, grid.h);
                Some((FootprintKey::new(grid, bcs, center, radius, samples), ball_footprint(grid, bcs, center, radius, samples)))
            })
            .collect();
        self.footprint_cache = cache;
        // The blend weight of a face: φ for the volume fraction; for the interpolated surface,
        // 1 inside the ball and 0 outside (the next DLM step sets the surface faces).
        let interpolated = self.boundary == SurfaceTreatment::Interpolated;
        let weight = |f: &FaceWeight, radius: f64| -> f64 {
            if interpolated {
                let rr = f.r[0] * f.r[0] + f.r[1] * f.r[1] + f.r[2] * f.r[2];
                if rr <= radius * radius { 1.0 } else { 0.0 }
            } else {
                f.phi.min(1.0)
            }
        };
        // The rigid velocities on each footprint (parallel), then the blend in particle order
        // (footprints of touching particles share faces).
        let rigid: Vec<Vec<f64>> = self
            .particles
            .par_iter()
            .zip(self.footprint_cache.par_iter())
            .map(|(p, fp)| {
                let q = join::<D>(p.velocity, p.angular_velocity);
                fp.iter().flat_map(|(_, fp)| fp).map(|f| rigid_at::<D>(&q, f)).collect()
            })
            .collect();
        for ((fp, rigid), p) in self.footprint_cache.iter().zip(&rigid).zip(&self.particles) {
            for (f, rig) in fp.iter().flat_map(|(_, fp)| fp).zip(rigid) {
                let v = u[f.axis][f.idx];
                u[f.axis][f.idx] = v + weight(f, p.radius) * (rig - v);
                if f.mirror != usize::MAX {
                    u[f.axis][f.mirror] = u[f.axis][f.idx];
                }
            }
        }
    }

    /// Cell-centred solid fraction (for output) at the current positions, clamped to [0, 1]:
    /// the mean of the fractions of the two x-faces of each cell (their control volumes are
    /// the cell shifted by ∓h/2, so the mean is the cell's own fraction to O(h²)). Costs one
    /// footprint per particle; touches only the cells the particles cover.
    pub fn solid_fraction(&self, grid: &MacGrid<D>, bcs: &Boundaries) -> Vec<f64> {
        let mut out = vec![0.0; grid.num_cells()];
        let fd = grid.face_dims(0);
        let cd = grid.cell_dims();
        let fps: Vec<Vec<FaceWeight>> = self
            .particles
            .par_iter()
            .map(|p| ball_footprint(grid, bcs, p.position_xyz(), p.radius, self.samples))
            .collect();
        // (Drawn at the true radius: this is the geometric fraction, for output.)
        for fp in &fps {
            for f in fp.iter().filter(|f| f.axis == 0) {
                let [i, j, k] = MacGrid::<D>::unidx(fd, f.idx);
                // Face i borders cells i − 1 and i (periodic: cell n − 1 for face 0).
                if i < grid.n[0] {
                    out[MacGrid::<D>::idx(cd, i, j, k)] += 0.5 * f.phi;
                }
                if i > 0 {
                    out[MacGrid::<D>::idx(cd, i - 1, j, k)] += 0.5 * f.phi;
                } else if bcs.is_periodic(0) {
                    out[MacGrid::<D>::idx(cd, grid.n[0] - 1, j, k)] += 0.5 * f.phi;
                }
            }
        }
        for v in &mut out {
            *v = v.min(1.0);
        }
        out
    }

    /// Summary diagnostics (running maxima and final states).
    pub fn diagnostics(&self) -> ParticleDiagnostics {
        ParticleDiagnostics {
            count: self.particles.len(),
            max_particle_reynolds: self.max_re,
            max_constraint_residual: self.max_residual,
            steps: self.steps,
            particles: self
                .particles
                .iter()
                .enumerate()
                .map(|(i, p)| ParticleState {
                    id: p.id,
                    position: (0..D::N).map(|a| p.position[a]).collect(),
                    velocity: (0..D::N).map(|a| p.velocity[a]).collect(),
                    angular_velocity: p.angular_velocity.components(),
                    max_speed: self.max_speed.get(i).map_or(0.0, |m| m.0),
                    time_of_max_speed: self.max_speed.get(i).map_or(0.0, |m| m.1),
                })
                .collect(),
        }
    }

    /// Header of the particle history CSV: `time,id,x,y[,z],vx,vy[,vz],wz|wx,wy,wz,fx,fy[,fz],tz|tx,ty,tz`
    /// (force and torque are the hydrodynamic ones, [`Particle::force`] and [`Particle::torque`]).
    pub fn history_header() -> String {
        let ax = ["x", "y", "z"];
        let mut cols = vec!["time".to_string(), "id".to_string()];
        cols.extend(ax[..D::N].iter().map(|a| a.to_string()));
        cols.extend(ax[..D::N].iter().map(|a| format!("v{a}")));
        let ang: &[&str] = if D::N == 2 { &["z"] } else { &ax };
        cols.extend(ang.iter().map(|a| format!("w{a}")));
        cols.extend(ax[..D::N].iter().map(|a| format!("f{a}")));
        cols.extend(ang.iter().map(|a| format!("t{a}")));
        cols.join(",")
    }

    /// Append one row per particle at `time` to a history CSV (write [`Self::history_header`]
    /// first). Numbers in Rust's shortest round-trip form.
    pub fn write_history<W: std::io::Write>(&self, w: &mut W, time: f64) -> std::io::Result<()> {
        for p in &self.particles {
            let mut row = format!("{time},{}", p.id);
            let mut push = |x: f64| {
                row.push(',');
                row.push_str(&x.to_string());
            };
            for a in 0..D::N {
                push(p.position[a]);
            }
            for a in 0..D::N {
                push(p.velocity[a]);
            }
            for c in p.angular_velocity.components() {
                push(c);
            }
            for a in 0..D::N {
                push(p.force[a]);
            }
            for c in p.torque.components() {
                push(c);
            }
            writeln!(w, "{row}")?;
        }
        Ok(())
    }

    /// Which particles have a neighbour (minimum image on periodic axes) closer than
    /// R_i + R_j + 2h, found through cells of side 2 R_max + 2h; all of them when the box is
    /// less than three such cells along a periodic axis.
    fn crowded(&self, grid: &MacGrid<D>, bcs: &Boundaries) -> Vec<bool> {
        let n = self.particles.len();
        let r_max = self.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        let side = 2.0 * r_max + 2.0 * grid.h;
        let mut m = [1i64; 3];
        for a in 0..D::N {
            m[a] = ((grid.length(a) / side).floor() as i64).max(1);
            if bcs.is_periodic(a) && m[a] < 3 {
                return vec![true; n];
            }
        }
        let cell_of = |p: &Particle<D>| {
            let mut c = [0i64; 3];
            for a in 0..D::N {
                let x = (p.position[a] - grid.origin[a]) / grid.length(a);
                c[a] = ((x * m[a] as f64).floor() as i64).clamp(0, m[a] - 1);
            }
            c
        };
        let flat = |c: [i64; 3]| (c[2] * m[1] + c[1]) * m[0] + c[0];
        let mut sorted: Vec<(i64, usize)> = self.particles.iter().enumerate().map(|(i, p)| (flat(cell_of(p)), i)).collect();
        sorted.sort_unstable();
        let span = if D::N == 2 { [-1i64..=1, -1..=1, 0..=0] } else { [-1i64..=1, -1..=1, -1..=1] };
        self.particles
            .par_iter()
            .enumerate()
            .map(|(i, p)| {
                let c = cell_of(p);
                for dz in span[2].clone() {
                    for dy in span[1].clone() {
                        for dx in span[0].clone() {
                            let mut q = [c[0] + dx, c[1] + dy, c[2] + dz];
                            let mut inside = true;
                            for a in 0..D::N {
                                if bcs.is_periodic(a) {
                                    q[a] = q[a].rem_euclid(m[a]);
                                } else if q[a] < 0 || q[a] >= m[a] {
                                    inside = false;
                                }
                            }
                            if !inside {
                                continue;
                            }
                            let key = flat(q);
                            let start = sorted.partition_point(|e| e.0 < key);
                            for &(k, j) in &sorted[start..] {
                                if k != key {
                                    break;
                                }
                                if j == i {
                                    continue;
                                }
                                let o = &self.particles[j];
                                let mut d2 = 0.0;
                                for a in 0..D::N {
                                    let mut d = p.position[a] - o.position[a];
                                    if bcs.is_periodic(a) {
                                        let l = grid.length(a);
                                        d -= l * (d / l).round();
                                    }
                                    d2 += d * d;
                                }
                                let lim = p.radius + o.radius + 2.0 * grid.h;
                                if d2 < lim * lim {
                                    return true;
                                }
                            }
                        }
                    }
                }
                false
            })
            .collect()
    }

    /// Numbers per particle in [`Self::export_state`]: position, velocity, angular velocity
    /// (3 each), orientation quaternion (4), force, torque, multiplier force and torque (3 each),
    /// largest speed so far and its time.
    const STATE_PER_PARTICLE: usize = 27;
    /// Numbers per lagged multiplier face: particle, axis, face, mirror face (−1: none), lever
    /// arm (3), λ.
    const STATE_PER_LAG: usize = 8;

    /// Everything of the particles that the next step reads, as flat numbers (checkpoints):
    /// `(scalars, particles, lagged multiplier)`. [`Self::import_state`] restores it bitwise.
    /// Call it between steps (external forces are cleared by each step).
    pub fn export_state(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let scalars = vec![self.particles.len() as f64, self.last_fluid_density, self.max_re, self.max_residual, self.steps as f64];
        let mut parts = Vec::with_capacity(self.particles.len() * Self::STATE_PER_PARTICLE);
        for (i, p) in self.particles.iter().enumerate() {
            parts.extend_from_slice(&D::to_xyz(p.position));
            parts.extend_from_slice(&D::to_xyz(p.velocity));
            parts.extend_from_slice(&p.angular_velocity.to_xyz());
            parts.extend_from_slice(p.orientation.coords.as_slice());
            parts.extend_from_slice(&D::to_xyz(p.force));
            parts.extend_from_slice(&p.torque.to_xyz());
            parts.extend_from_slice(&D::to_xyz(p.force_lambda));
            parts.extend_from_slice(&p.torque_lambda.to_xyz());
            let m = self.max_speed.get(i).copied().unwrap_or((0.0, 0.0));
            parts.extend_from_slice(&[m.0, m.1]);
        }
        let mut lag = Vec::new();
        for (i, l) in self.lagged.iter().enumerate() {
            for f in l {
                let mirror = if f.mirror == usize::MAX { -1.0 } else { f.mirror as f64 };
                lag.extend_from_slice(&[i as f64, f.axis as f64, f.idx as f64, mirror, f.r[0], f.r[1], f.r[2], f.lambda]);
            }
        }
        (scalars, parts, lag)
    }

    /// Restore what [`Self::export_state`] wrote, into a system built from the same scene; an
    /// error says what does not match.
    pub fn import_state(&mut self, scalars: &[f64], parts: &[f64], lag: &[f64]) -> Result<(), String> {
        let n = self.particles.len();
        if scalars.len() != 5 || scalars[0] != n as f64 {
            return Err(format!("the checkpoint has {} particles, the scene {n}", scalars.first().copied().unwrap_or(-1.0)));
        }
        if parts.len() != n * Self::STATE_PER_PARTICLE || !lag.len().is_multiple_of(Self::STATE_PER_LAG) {
            return Err("particle arrays have the wrong length".into());
        }
        let index = |x: f64, bound: usize, what: &str| {
            if x >= 0.0 && x.fract() == 0.0 && (x as usize) < bound {
                Ok(x as usize)
            } else {
                Err(format!("lagged multiplier: {what} {x} out of range"))
            }
        };
        let mut lagged = vec![Vec::new(); n];
        for c in lag.chunks_exact(Self::STATE_PER_LAG) {
            let i = index(c[0], n, "particle")?;
            let axis = index(c[1], D::N, "axis")?;
            let idx = index(c[2], usize::MAX, "face")?;
            let mirror = if c[3] == -1.0 { usize::MAX } else { index(c[3], usize::MAX, "mirror face")? };
            lagged[i].push(LagFace { axis, idx, mirror, r: [c[4], c[5], c[6]], lambda: c[7] });
        }
        for (p, c) in self.particles.iter_mut().zip(parts.chunks_exact(Self::STATE_PER_PARTICLE)) {
            let v3 = |k: usize| [c[k], c[k + 1], c[k + 2]];
            p.position = D::from_slice(&c[0..3]);
            p.velocity = D::from_slice(&c[3..6]);
            p.angular_velocity = D::AngVector::from_xyz(v3(6));
            p.orientation = nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(c[12], c[9], c[10], c[11]));
            p.force = D::from_slice(&c[13..16]);
            p.torque = D::AngVector::from_xyz(v3(16));
            p.force_lambda = D::from_slice(&c[19..22]);
            p.torque_lambda = D::AngVector::from_xyz(v3(22));
        }
        self.max_speed = parts.chunks_exact(Self::STATE_PER_PARTICLE).map(|c| (c[25], c[26])).collect();
        self.lagged = lagged;
        self.last_fluid_density = scalars[1];
        self.max_re = scalars[2];
        self.max_residual = scalars[3];
        self.steps = scalars[4] as usize;
        self.lag_applied = false;
        for e in &mut self.external {
            *e = (D::zero(), D::AngVector::default());
        }
        Ok(())
    }
}

/// Generalised coordinates q = (V, ω_active): V in rows 0..D, ω in rows D.. (z only in 2D).
fn join<D: Dim>(v: D::Vector, w: D::AngVector) -> Vec6 {
    let mut q = Vec6::zeros();
    for a in 0..D::N {
        q[a] = v[a];
    }
    let w = w.to_xyz();
    if D::N == 2 {
        q[2] = w[2];
    } else {
        q[3] = w[0];
        q[4] = w[1];
        q[5] = w[2];
    }
    q
}

/// Inverse of [`join`].
fn split<D: Dim>(q: &Vec6) -> (D::Vector, D::AngVector) {
    let v = D::from_slice(&q.as_slice()[..D::N]);
    let w = if D::N == 2 { [0.0, 0.0, q[2]] } else { [q[3], q[4], q[5]] };
    (v, D::AngVector::from_xyz(w))
}

/// Row J_f of the map q ↦ (V + ω × r_f)·e_a for face f of component a.
fn jacobian_row<D: Dim>(f: &FaceWeight) -> Vec6 {
    let mut j = Vec6::zeros();
    let a = f.axis;
    j[a] = 1.0;
    let r = f.r;
    // (e_c × r)_a for c = x, y, z.
    let ec_cross_r = |c: usize| -> f64 {
        let cr = match c {
            0 => [0.0, -r[2], r[1]],
            1 => [r[2], 0.0, -r[0]],
            _ => [-r[1], r[0], 0.0],
        };
        cr[a]
    };
    if D::N == 2 {
        j[2] = ec_cross_r(2);
    } else {
        for c in 0..3 {
            j[3 + c] = ec_cross_r(c);
        }
    }
    j
}

/// The rigid velocity component at face f for generalised velocity q.
fn rigid_at<D: Dim>(q: &Vec6, f: &FaceWeight) -> f64 {
    jacobian_row::<D>(f).dot(q)
}

/// An outward neighbour of an interpolated face, as a face of its own (for its lever arm).
fn neighbour(f: &FaceWeight, nb: usize, r_nb: [f64; 3]) -> FaceWeight {
    FaceWeight { axis: f.axis, idx: nb, mirror: usize::MAX, phi: 1.0, r: r_nb }
}

/// The velocity the constraint asks of face f for generalised velocity q: the rigid motion, or
/// with an interpolation `U_f + Σ_k c_k (ũ_k − U_k)`.
fn target_at<D: Dim>(q: &Vec6, f: &FaceWeight, it: Option<&Interp>, u: &[Vec<f64>; 3]) -> f64 {
    let mut t = rigid_at::<D>(q, f);
    if let Some(it) = it {
        for (c, nb, r_nb) in it.terms() {
            t += c * (u[f.axis][nb] - rigid_at::<D>(q, &neighbour(f, nb, r_nb)));
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::PrescribedMotion;
    use dem_collisions::{D2, D3};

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
        let info = sys.project(&g, &Boundaries::closed(), &mut u, 1.0, 0.01, [0.0; 3], 1e-3, 1e-3).unwrap();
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
            sys.particles[0].velocity[0] = 0.2;
            let vn = sys.particles[0].velocity;
            let wn = sys.particles[0].angular_velocity;
            let dt = 1e-2;
            let info = sys.project(&g, &Boundaries::closed(), &mut u, 1.0, 0.01, grav3, dt, dt).unwrap();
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
            sys.project(&g, &Boundaries::closed(), &mut u, 1.0, 0.01, grav, 1e-3, 1e-3).unwrap();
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
                let info = sys.project(&g, &Boundaries::closed(), &mut u, 1.0, 0.01, [0.0; 3], 1e-3, 1e-3).unwrap();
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
        sys.project(&g, &bcs, &mut u, 1.0, 0.01, [0.0; 3], 1e-3, 1e-3).unwrap();
        for a in 0..D::N {
            assert!((sys.particles[0].velocity[a] - [0.3, -0.1, 0.2][a]).abs() < 1e-12);
        }
        // Move it across the boundary: position wraps into the box.
        let mut m = PrescribedMotion::default();
        m.velocity[0] = -10.0;
        sys.particles[0].motion = Motion::Prescribed(m);
        sys.particles[0].velocity[0] = -10.0;
        let x0 = sys.particles[0].position[0];
        sys.project(&g, &bcs, &mut u, 1.0, 0.01, [0.0; 3], 1e-2, 1e-2).unwrap();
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
