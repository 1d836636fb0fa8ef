//! The time loop: a step is a list of named stages (advection, viscous, projection, and the
//! particle stages once particles exist), with step control, guards and outputs.

pub mod checkpoint;
pub mod monitor;
mod summary;

pub use summary::{CFL_ADVICE, PARTICLE_COURANT_ADVICE, Diagnostics, RetryRecord, RunSummary, SteadyReport};

use crate::fluid::{FluidStepInfo, NavierStokes, StepError};
use crate::coupling::{self, CouplingError, Stage, StepContext, StepStart};
pub use crate::coupling::Contacts;
use crate::particles::{ParticleError, ParticleSystem};
use dem_collisions::{ContactForces, DemError, DemStepper, ParticleSet, Walls};
use crate::grid::MacGrid;
use crate::scene::{InitialConfig, RunLength, SceneParams, StepControl};
use dem_collisions::Dim;
use std::collections::BTreeMap;
use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::path::{Path, PathBuf};

/// A run that had to stop.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The fluid step failed.
    #[error(transparent)]
    Step(#[from] StepError),
    /// The Courant number exceeds its limit with a fixed time step.
    #[error("CFL exceeded at step {step} (t = {time:.6e}): Courant number {cfl:.3} > limit {limit} with dt = {dt:.3e}; reduce time.dt or use time.cfl")]
    CflExceeded {
        /// Step.
        step: u64,
        /// Time.
        time: f64,
        /// Courant number.
        cfl: f64,
        /// Its limit.
        limit: f64,
        /// The step.
        dt: f64,
    },
    /// An output writer (VTK frames, pictures) failed.
    #[error("output failed at step {step} (t = {time:.6e}): {source}")]
    Output {
        /// Step.
        step: u64,
        /// Time.
        time: f64,
        /// Cause.
        #[source]
        source: ObserverError,
    },
    /// The scene's particles or collisions are invalid.
    #[error("{path}: {message}")]
    Scene {
        /// Scene file.
        path: PathBuf,
        /// What is wrong (names the key).
        message: String,
    },
    /// The particle step failed (non-finite state, a particle leaving the box).
    #[error("particle step failed at step {step} (t = {time:.6e}): {source}")]
    Particles {
        /// Step.
        step: u64,
        /// Time.
        time: f64,
        /// Cause.
        #[source]
        source: ParticleError,
    },
    /// The DEM sub-steps failed (a particle left the box or a non-finite state).
    #[error("DEM sub-steps failed at step {step} (t = {time:.6e}): {source}")]
    Dem {
        /// Step.
        step: u64,
        /// Time.
        time: f64,
        /// Cause.
        #[source]
        source: DemError,
    },
    /// Two particles (or a particle and a wall) overlap beyond the collision model's bound.
    #[error("excessive overlap at step {step} (t = {time:.6e}): particle {i} and {partner}: overlap {ratio:.3} of the radius > limit {limit}")]
    ExcessiveOverlap {
        /// Step.
        step: u64,
        /// Time.
        time: f64,
        /// First particle id.
        i: usize,
        /// The other particle or the wall.
        partner: String,
        /// Overlap / radius.
        ratio: f64,
        /// Allowed.
        limit: f64,
    },
    /// A checkpoint could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] checkpoint::CheckpointError),
    /// `--resume` of a scene that differs from the checkpoint's in a key that changes the physics.
    #[error("{checkpoint}: written by a run of another scene; --resume continues only the same scene (output.*, time.until, time.steps, time.steady, checkpoint.*, title, solver.verify and the step control time.dt, time.cfl, time.dt_max, time.cfl_limit, time.retries, time.retry_factor may change; docs/reliability.md). Differing: {}", keys.join("; "))]
    SceneChanged {
        /// The checkpoint.
        checkpoint: PathBuf,
        /// Each differing key with its two values.
        keys: Vec<String>,
    },
    /// The run was asked to stop (Ctrl-C, SIGTERM, SIGHUP); a checkpoint was written.
    #[error("interrupted at step {step} (t = {time:.6e}); checkpoint {checkpoint}")]
    Interrupted {
        /// Step.
        step: u64,
        /// Time.
        time: f64,
        /// The checkpoint written.
        checkpoint: PathBuf,
    },
    /// A guard tripped (and any retries failed) in a run that writes checkpoints.
    #[error("{source}; resume from checkpoint {checkpoint} with --resume (e.g. with a smaller time.dt or time.retries)")]
    GuardStop {
        /// What tripped.
        source: Box<SimError>,
        /// The checkpoint of the last good state.
        checkpoint: PathBuf,
    },
    /// Output could not be written.
    #[error("{path}: cannot write: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
}

/// What an observer of the time loop may fail with.
pub type ObserverError = Box<dyn std::error::Error + Send + Sync>;

/// Accumulated wall time per named stage.
#[derive(Clone, Debug, Default)]
pub struct StageTimes(pub BTreeMap<String, f64>);

impl StageTimes {
    /// Add seconds to a stage.
    pub fn add(&mut self, name: &str, s: f64) {
        match self.0.get_mut(name) {
            Some(v) => *v += s,
            None => {
                self.0.insert(name.to_string(), s);
            }
        }
    }

    /// Run `f` as `stage`, adding its wall time.
    pub fn timed<T>(&mut self, stage: Stage, f: impl FnOnce() -> T) -> T {
        let clock = std::time::Instant::now();
        let out = f();
        self.add(stage.name(), clock.elapsed().as_secs_f64());
        out
    }

    /// Seconds over all stages.
    pub fn total(&self) -> f64 {
        self.0.values().sum()
    }
}

/// A failed particle stage as the run's error, at `step` and `time`.
fn coupling_failure(e: CouplingError, step: u64, time: f64) -> SimError {
    match e {
        CouplingError::ExcessiveOverlap { id, partner, ratio, limit } => SimError::ExcessiveOverlap { step, time, i: id, partner, ratio, limit },
        CouplingError::Particles(source) => SimError::Particles { step, time, source },
        CouplingError::Dem(source) => SimError::Dem { step, time, source },
    }
}

/// The running particle diagnostics after a step's particle stages.
fn note_particles<D: Dim>(d: &mut Diagnostics, p: &ParticleSystem<D>, info: &crate::particles::DlmInfo, ctx: &StepContext<'_, D>) {
    d.max_particle_reynolds = d.max_particle_reynolds.max(info.max_particle_reynolds);
    d.max_constraint_residual = d.max_constraint_residual.max(info.constraint_residual);
    // The seed's "averaged particle Reynolds number" (Glowinski et al. 2001, S1): the mean of
    // |V| d / ν over the free particles at the end of the step; and the largest speed, for how
    // far a free particle moves per step in cells (the volume fraction's settling speed grows
    // with it; particles module doc).
    let nu = ctx.fluid.viscosity;
    let (sum, n, fastest) = p.particles.iter().filter(|q| q.motion.is_free()).fold((0.0, 0usize, 0.0f64), |(s, n, m), q| {
        let speed = D::norm(q.velocity);
        (s + speed * q.diameter(), n + 1, m.max(speed))
    });
    d.max_particle_courant = d.max_particle_courant.max(fastest * ctx.dt / ctx.grid.h);
    if n > 0 && nu > 0.0 {
        d.max_mean_particle_reynolds = d.max_mean_particle_reynolds.max(sum / (n as f64 * nu));
    }
}

/// What one whole step did.
#[derive(Copy, Clone, Debug)]
pub struct StepInfo {
    /// Step number after the step.
    pub step: u64,
    /// Time after the step.
    pub time: f64,
    /// The step size used.
    pub dt: f64,
    /// Courant number of the step.
    pub cfl: f64,
    /// The fluid stages.
    pub fluid: FluidStepInfo,
}

/// A scene built into a model, ready to step.
pub struct Simulation<D: Dim> {
    /// The validated scene.
    pub params: SceneParams,
    /// The fluid solver.
    pub fluid: NavierStokes<D>,
    /// Seconds per stage.
    pub stages: StageTimes,
    /// Running diagnostics.
    pub diagnostics: Diagnostics,
    /// When set, the run stops at the end of the step and writes a checkpoint.
    pub stop: Option<Arc<AtomicBool>>,
    /// Rigid particles, when the scene has a `[particles]` table.
    pub particles: Option<ParticleSystem<D>>,
    /// Contacts, when the scene has a `[collisions]` table (and particles).
    pub contacts: Option<Contacts<D>>,
    /// Scale of the scene's step after guard retries (`time.retries`; 1: none in effect).
    pub dt_scale: f64,
    /// The copy of the state a retry goes back to, kept between steps so that its arrays are
    /// reused.
    spare_snapshot: Option<Snapshot>,
}

/// The state at the start of a step, to go back to when a guard trips.
struct Snapshot {
    fluid: crate::fluid::FluidState,
    extra: checkpoint::ExtraArrays,
    diagnostics: Diagnostics,
}

impl SimError {
    /// Whether this is a guard on the state of the run (which a retry with a smaller step may
    /// cure), rather than a set-up, input or output error.
    pub fn is_guard(&self) -> bool {
        match self {
            SimError::CflExceeded { .. } | SimError::Particles { .. } | SimError::ExcessiveOverlap { .. } => true,
            SimError::Step(e) => !e.is_setup(),
            _ => false,
        }
    }
}

/// The run's per-step callback (see [`Simulation::run`]).
type Observer<'a, S> = dyn FnMut(&S, Option<&StepInfo>) -> Result<(), ObserverError> + 'a;

impl<D: Dim> Simulation<D> {
    /// Build only what the scene names.
    pub fn build(params: SceneParams) -> Result<Self, SimError> {
        assert_eq!(params.dimension, D::N, "dispatch on the scene's dimension before building");
        let grid = MacGrid::<D>::new(&params.cells, params.h, &params.origin);
        let mut fluid = NavierStokes::new(grid, params.boundaries.clone(), params.fluid)?;
        fluid.verify_solves = params.verify_solves;
        fluid.viscous_method = params.viscous_method;
        fluid.relax_tol = params.relax_tol;
        // Every table was validated by the scene pass; this only builds.
        let particles = params.particles.as_ref().map(ParticleSystem::<D>::from_params);
        let contacts = params.contacts.as_ref().map(|c| {
            let g = &fluid.grid;
            let (mut lo, mut hi) = (D::zero(), D::zero());
            for a in 0..D::N {
                lo[a] = g.origin[a];
                hi[a] = g.origin[a] + g.length(a);
            }
            let mut walls = Walls::<D>::closed(lo, hi);
            for a in 0..D::N {
                if params.boundaries.is_periodic(a) {
                    walls = walls.with_periodic(a);
                }
            }
            let gravity = D::from_slice(&params.gravity[..D::N]);
            let stepper = c.sub_steps.clone().map(|sp| DemStepper::new(c.model.clone(), walls.clone(), gravity, sp));
            Contacts {
                model: c.model.clone(),
                walls,
                max_overlap_ratio: c.max_overlap_ratio,
                stepper,
                lubrication: c.lubrication.clone(),
                forces: ContactForces::new(),
                set: ParticleSet::new(),
                coupling: c.coupling,
            }
        });
        let mut sim = Self {
            params,
            fluid,
            stages: StageTimes::default(),
            diagnostics: Diagnostics::default(),
            stop: None,
            particles,
            contacts,
            dt_scale: 1.0,
            spare_snapshot: None,
        };
        sim.set_initial()?;
        Ok(sim)
    }

    fn set_initial(&mut self) -> Result<(), SimError> {
        match self.params.initial.clone() {
            InitialConfig::Rest {} => {}
            InitialConfig::TaylorGreen { amplitude, wavenumber } => {
                let o = self.params.origin;
                let k = wavenumber.unwrap_or(2.0 * std::f64::consts::PI / self.fluid.grid.length(0));
                self.fluid.set_velocity(|c, x| {
                    let (px, py) = (k * (x[0] - o[0]), k * (x[1] - o[1]));
                    match c {
                        0 => amplitude * px.sin() * py.cos(),
                        1 => -amplitude * px.cos() * py.sin(),
                        _ => 0.0,
                    }
                })?;
                self.fluid.project_velocity()?;
            }
            InitialConfig::Vortex { center, radius, speed } => {
                // Gaussian vortex with peak swirl `speed` at r ≈ 1.12 radius.
                let a = speed / 0.6382;
                self.fluid.set_velocity(|c, x| {
                    let (dx, dy) = (x[0] - center[0], x[1] - center[1]);
                    let r2 = (dx * dx + dy * dy) / (radius * radius);
                    let s = if r2 < 1e-30 { 0.0 } else { a * (1.0 - (-r2).exp()) / r2.sqrt() / r2.sqrt() };
                    let inv_r = 1.0 / radius;
                    match c {
                        0 => -s * dy * inv_r,
                        1 => s * dx * inv_r,
                        _ => 0.0,
                    }
                })?;
                self.fluid.project_velocity()?;
            }
        }
        Ok(())
    }

    /// The step size the next step will use (bounded so as not to pass `end`).
    pub fn next_dt(&self, end: Option<f64>) -> f64 {
        let mut dt = match self.params.step {
            StepControl::Fixed(dt) => dt,
            StepControl::Cfl { cfl, dt_max } => {
                let c1 = self.fluid.cfl(1.0);
                if c1 > 0.0 { (cfl / c1).min(dt_max) } else { dt_max }
            }
        } * self.dt_scale;
        if let Some(end) = end {
            let left = end - self.fluid.time;
            // Do not leave a sliver: stretch the last step by up to 1e-9 relative.
            if left < dt * (1.0 + 1e-9) && left > 0.0 {
                dt = left;
            }
        }
        dt
    }

    /// One whole step of size `dt`, as its list of stages: the guard on the CFL number, the
    /// fluid stages (advection with the lagged multiplier's face forcing, viscous, projection:
    /// `fluid::NavierStokes::step`), then the particle stages of [`coupling`] (contacts,
    /// lubrication, DLM projection, DEM sub-steps, follow the motion) and the particle
    /// diagnostics. Each stage is timed once around its call (the fluid's three by the fluid
    /// step itself), so [`Self::stages`] holds disjoint times that add up to the time spent in
    /// steps. A failing particle stage names the step and time of the state it concerns: tⁿ for
    /// the contacts, tⁿ⁺¹ after the DLM step.
    pub fn step(&mut self, dt: f64) -> Result<StepInfo, SimError> {
        let (step0, t0) = (self.fluid.step_count, self.fluid.time);
        let cfl = self.stages.timed(Stage::Guards, || self.fluid.cfl(dt));
        if cfl > self.params.cfl_limit {
            return Err(SimError::CflExceeded { step: step0, time: t0, cfl, limit: self.params.cfl_limit, dt });
        }
        if let Some(p) = self.particles.as_mut() {
            // The previous step's multiplier acts on the fluid (incremental DLM, particles
            // module), as a sparse forcing on the faces the particles cover.
            // The marker surface's momentum balance needs the fluid's momentum inside each
            // particle at tⁿ.
            let (grid, bcs, u) = (&self.fluid.grid, &self.params.boundaries, &self.fluid.vel.u);
            self.stages.timed(Stage::Dlm, || p.observe_interior(grid, bcs, u));
            let forcing = &mut self.fluid.face_forcing;
            self.stages.timed(Stage::Dlm, || p.fluid_face_forcing(forcing));
        }
        let fi = self.fluid.step(dt)?;
        for (stage, s) in [(Stage::Advection, fi.advection_seconds), (Stage::Viscous, fi.viscous_seconds), (Stage::Projection, fi.projection_seconds), (Stage::Guards, fi.guard_seconds)] {
            self.stages.add(stage.name(), s);
        }
        if let Some(p) = self.particles.as_mut() {
            // The particle stages change the velocity: the fluid's cached maxima go stale.
            self.fluid.velocity_changed();
            let t1 = self.fluid.time;
            let ctx = StepContext { grid: &self.fluid.grid, bcs: &self.params.boundaries, fluid: &self.params.fluid, gravity: self.params.gravity, dt, time: t1 };
            let (stages, d, vel) = (&mut self.stages, &mut self.diagnostics, &mut self.fluid.vel);
            let after = |e| coupling_failure(e, step0 + 1, t1);
            // The centres at tⁿ, kept when DEM sub-steps re-integrate the step.
            let mut start: Option<StepStart<D>> = None;
            if let Some(c) = self.contacts.as_mut() {
                let info = stages.timed(Stage::Contacts, || coupling::contacts(&ctx, p, c)).map_err(|e| {
                    if let CouplingError::ExcessiveOverlap { ratio, .. } = &e {
                        d.max_overlap_ratio = d.max_overlap_ratio.max(*ratio);
                    }
                    coupling_failure(e, step0, t0)
                })?;
                if let Some(r) = info.max_overlap_ratio {
                    d.max_overlap_ratio = d.max_overlap_ratio.max(r);
                }
                if info.sub_steps {
                    start = Some(StepStart::of(p));
                }
                stages.timed(Stage::Lubrication, || coupling::lubrication(p, c)).map_err(after)?;
            }
            // (With sub-steps the particles move again below: the marker surface spreads its
            // multiplier once, at the end.)
            p.set_motion_follows(start.is_some());
            let info = stages.timed(Stage::Dlm, || coupling::projection(&ctx, p, vel)).map_err(after)?;
            if let (Some(start), Some(c)) = (start, self.contacts.as_mut()) {
                let ai = stages.timed(Stage::SubSteps, || coupling::sub_steps(&ctx, p, c)).map_err(after)?;
                if let Some(o) = ai.max_overlap {
                    d.max_overlap_ratio = d.max_overlap_ratio.max(o.ratio);
                }
                stages.timed(Stage::FollowMotion, || coupling::follow_motion(&ctx, p, c, &start, vel)).map_err(after)?;
            }
            stages.timed(Stage::Guards, || note_particles(d, p, &info, &ctx));
        }
        let d = &mut self.diagnostics;
        d.max_cfl = d.max_cfl.max(cfl);
        if cfl > CFL_ADVICE {
            d.steps_above_cfl_advice += 1;
        }
        if let Some(r) = fi.max_solve_residual {
            d.max_solve_residual = Some(d.max_solve_residual.map_or(r, |m: f64| m.max(r)));
        }
        Ok(StepInfo { step: self.fluid.step_count, time: self.fluid.time, dt, cfl, fluid: fi })
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot { fluid: self.fluid.save_state(), extra: self.export_particle_state(), diagnostics: self.diagnostics.clone() }
    }

    /// [`Self::snapshot`] into `into`, reusing its fluid arrays when it holds one.
    fn snapshot_into(&self, into: &mut Option<Snapshot>) {
        match into {
            Some(s) => {
                self.fluid.save_state_into(&mut s.fluid);
                s.extra = self.export_particle_state();
                s.diagnostics.clone_from(&self.diagnostics);
            }
            None => *into = Some(self.snapshot()),
        }
    }

    fn restore(&mut self, s: &Snapshot) -> Result<(), SimError> {
        self.fluid.restore_state(s.fluid.clone())?;
        self.import_particle_state(Path::new("(state before the step)"), s.extra.clone())?;
        self.diagnostics = s.diagnostics.clone();
        Ok(())
    }

    /// One step of size `dt` under the scene's retry policy (`time.retries`): when a guard
    /// trips, go back to the start of the step and retry with the step cut, up to the allowed
    /// number of times; the cut stays in effect and grows back by 1/√factor per good step, and
    /// the step is never cut below factor^retries of the scene's (then the run stops).
    /// When the guard still trips and the run writes checkpoints, the error names the
    /// checkpoint to resume from ([`SimError::GuardStop`]): the state before the step when it
    /// was kept for retries, else the newest periodic checkpoint (a run that checkpoints writes
    /// one at its start).
    fn step_guarded(&mut self, dt: f64, keep: Option<(&Path, f64, Option<u64>, &checkpoint::RunMarks)>) -> Result<StepInfo, SimError> {
        let retries = self.params.retries;
        // (The state before the step is kept in the arrays of the last step's copy.)
        let mut snap = self.spare_snapshot.take();
        if retries > 0 {
            self.snapshot_into(&mut snap);
        }
        let (mut dt, mut cuts) = (dt, 0);
        loop {
            let e = match self.step(dt) {
                Ok(info) => {
                    if cuts == 0 {
                        self.dt_scale = (self.dt_scale / self.params.retry_factor.sqrt()).min(1.0);
                    }
                    self.spare_snapshot = snap;
                    return Ok(info);
                }
                Err(e) if e.is_guard() => e,
                Err(e) => return Err(e),
            };
            let Some(snap) = snap.as_ref() else {
                return match keep.and_then(|(dir, _, _, _)| checkpoint::list(dir).into_iter().next()) {
                    Some(checkpoint) => Err(SimError::GuardStop { source: Box::new(e), checkpoint }),
                    None => Err(e),
                };
            };
            self.restore(snap)?;
            // The cut carried over from earlier steps counts too: the step never falls below
            // factor^retries of the scene's (a run that trips its guards every few steps would
            // otherwise crawl on with an ever smaller step instead of stopping).
            let floor = self.params.retry_factor.powi(retries as i32) * (1.0 - 1e-9);
            if cuts < retries && self.dt_scale * self.params.retry_factor >= floor {
                cuts += 1;
                dt *= self.params.retry_factor;
                self.dt_scale *= self.params.retry_factor;
                eprintln!("step {} (t = {:.6e}): {e}; retrying with dt = {dt:.3e} (cut {cuts} of {retries})", self.fluid.step_count, self.fluid.time);
                self.diagnostics.retries.push(RetryRecord { step: self.fluid.step_count, time: self.fluid.time, dt, reason: e.to_string() });
                continue;
            }
            return match keep {
                Some((dir, next_history, last_row, marks)) => {
                    let checkpoint = self.write_checkpoint(dir, next_history, last_row, marks)?;
                    Err(SimError::GuardStop { source: Box::new(e), checkpoint })
                }
                None => Err(e),
            };
        }
    }

    /// Write a checkpoint of the current state into `dir`, with where the run stands in its
    /// outputs (`marks`).
    pub fn write_checkpoint(&self, dir: &Path, next_history: f64, last_history_step: Option<u64>, marks: &checkpoint::RunMarks) -> Result<PathBuf, SimError> {
        let header = checkpoint::CheckpointHeader {
            dimension: D::NAME.into(),
            cells: self.params.cells[..D::N].to_vec(),
            time: self.fluid.time,
            step: self.fluid.step_count,
            dt_prev: None,
            next_history,
            last_history_step,
            diagnostics: self.diagnostics.clone(),
            dt_scale: self.dt_scale,
            marks: marks.clone(),
            fingerprint: checkpoint::fingerprint(&self.params),
            arrays: Vec::new(),
        };
        // Whole arrays (gathered from every rank when the stencils are split: collective).
        let state = self.fluid.gathered_state();
        let header = checkpoint::CheckpointHeader { dt_prev: state.dt_prev, ..header };
        Ok(checkpoint::write(dir, &header, &state, &self.export_particle_state(), self.params.checkpoint_keep_every_steps)?)
    }

    /// The particle and contact state a checkpoint carries beyond the fluid's (empty without
    /// particles).
    fn export_particle_state(&self) -> checkpoint::ExtraArrays {
        let mut extra = Vec::new();
        if let Some(p) = &self.particles {
            let (scalars, parts, lag) = p.export_state();
            extra.push(("particles_scalars".to_string(), scalars));
            extra.push(("particles".to_string(), parts));
            extra.push(("particles_lagged".to_string(), lag));
            if p.boundary == crate::particles::SurfaceTreatment::Markers {
                extra.push(("particles_marker_lag".to_string(), p.export_marker_lag()));
            }
        }
        if let Some(c) = &self.contacts {
            extra.push(("contacts_history".to_string(), c.forces.export_history()));
            if let Some(st) = &c.stepper {
                extra.push(("dem_history".to_string(), st.contacts().export_history()));
                extra.push(("dem_step".to_string(), vec![st.step_count() as f64]));
            }
        }
        extra
    }

    /// Restore what [`Self::export_particle_state`] wrote; `path` names the checkpoint in errors.
    fn import_particle_state(&mut self, path: &Path, extra: checkpoint::ExtraArrays) -> Result<(), SimError> {
        let bad = |reason: String| SimError::Checkpoint(checkpoint::CheckpointError::Invalid { path: path.into(), reason });
        let mut map: BTreeMap<String, Vec<f64>> = extra.into_iter().collect();
        let mut take = |name: &str| map.remove(name).ok_or_else(|| bad(format!("no `{name}` array: the checkpoint was written by a run of another scene (particles or collisions differ)")));
        if let Some(p) = self.particles.as_mut() {
            let (s, a, l) = (take("particles_scalars")?, take("particles")?, take("particles_lagged")?);
            p.import_state(&s, &a, &l).map_err(|e| bad(e.to_string()))?;
            if p.boundary == crate::particles::SurfaceTreatment::Markers {
                p.import_marker_lag(&take("particles_marker_lag")?).map_err(|e| bad(e.to_string()))?;
            }
        }
        if let Some(c) = self.contacts.as_mut() {
            c.forces.import_history(&take("contacts_history")?).map_err(|e| bad(e.to_string()))?;
            if let Some(st) = c.stepper.as_mut() {
                st.contacts_mut().import_history(&take("dem_history")?).map_err(|e| bad(e.to_string()))?;
                let n = take("dem_step")?;
                st.set_step_count(n.first().copied().unwrap_or(0.0) as u64);
            }
        }
        if let Some(name) = map.keys().next() {
            return Err(bad(format!("array `{name}` has no place in this scene (particles or collisions differ)")));
        }
        Ok(())
    }

    /// Kinetic energy per unit density, ½∫|u|² (face sums times cell volume).
    pub fn kinetic_energy(&self) -> f64 {
        let v = self.fluid.grid.cell_volume();
        if self.fluid.is_split() {
            // The same sums in the same order, the ranks adding their planes in turn.
            let s = self.fluid.ordered_sums(|_, _, x| x * x);
            return s[..D::N].iter().sum::<f64>() * 0.5 * v;
        }
        (0..D::N).map(|a| self.fluid.vel.u[a].iter().map(|x| x * x).sum::<f64>()).sum::<f64>() * 0.5 * v
    }

    /// Box-mean fluid velocity (see [`monitor::mean_velocity`]).
    pub fn mean_velocity(&self) -> [f64; 3] {
        if self.fluid.is_split() {
            let (grid, bcs) = (&self.fluid.grid, &self.params.boundaries);
            let s = self.fluid.ordered_sums(|a, q, v| monitor::mean_weight(grid, bcs, a, q) * v);
            return monitor::mean_from_sums(grid, s);
        }
        monitor::mean_velocity(&self.fluid.grid, &self.params.boundaries, &self.fluid.vel.u)
    }

    /// Header of the fluid history (`fluid.csv`, or `history.csv` without particles).
    pub fn fluid_history_header() -> String {
        let mean = ["mean_ux", "mean_uy", "mean_uz"][..D::N].join(",");
        format!("time,step,dt,kinetic_energy,max_divergence,cfl,{mean}")
    }

    /// Run to the scene's end (or the overrides), writing `history.csv` and `summary.json` into
    /// `out`, and calling `observer` once before the first step (with `None`) and after every
    /// step; an observer error stops the run. The observer's wall time counts as the `output`
    /// stage.
    ///
    /// The end is a time or a step number of the whole run (`steps` counts from step 0, also on
    /// resume), so that a run ends at the same step whether or not it was interrupted. With
    /// `resume`, the newest valid checkpoint in `out/checkpoints` is loaded (refused when the
    /// scene's fingerprint differs, naming the keys), the history files are cut back to their
    /// length at that checkpoint (which drops torn rows and rows written after it) and
    /// continued, and the summary describes the whole run (steps, time, wall and stage times
    /// summed over the segments, extremes).
    pub fn run(
        &mut self,
        out: &Path,
        until: Option<f64>,
        steps: Option<u64>,
        resume: bool,
        mut observer: impl FnMut(&Self, Option<&StepInfo>) -> Result<(), ObserverError>,
    ) -> Result<RunSummary, SimError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |e| SimError::Io { path: path.clone(), source: e }
        };
        std::fs::create_dir_all(out).map_err(io(out))?;
        let (end_time, end_steps) = match (until, steps, self.params.length) {
            (Some(t), _, _) => (Some(t), None),
            (None, Some(s), _) => (None, Some(s)),
            (None, None, RunLength::Until(t)) => (Some(t), None),
            (None, None, RunLength::Steps(s)) => (None, Some(s)),
        };
        // Fluid-only runs keep the fluid quantities in history.csv; with particles, history.csv
        // has one row per particle per output time and the fluid quantities go to fluid.csv.
        let mut hists: Vec<History> = Vec::new();
        let fluid_name = if self.particles.is_some() { "fluid.csv" } else { "history.csv" };
        hists.push(History::new(out, fluid_name, Self::fluid_history_header()));
        if self.particles.is_some() {
            hists.push(History::new(out, "history.csv", ParticleSystem::<D>::history_header()));
        }
        let ckpt_dir = out.join("checkpoints");
        // Down to foam/<time>/lagrangian/<cloud>/.
        remove_temporaries(out, 4);
        let mut next_out = self.fluid.time;
        let mut last_row: Option<u64> = None;
        let mut marks = checkpoint::RunMarks::default();
        if resume {
            let (path, header, state, extra) = checkpoint::newest(&ckpt_dir)?;
            if header.dimension != D::NAME || header.cells != self.params.cells[..D::N] {
                return Err(SimError::Checkpoint(checkpoint::CheckpointError::Invalid {
                    path: path.clone(),
                    reason: format!("written for a {} grid of {:?} cells, the scene has a {} grid of {:?}", header.dimension, header.cells, D::NAME, &self.params.cells[..D::N]),
                }));
            }
            let keys = checkpoint::fingerprint_diff(&header.fingerprint, &checkpoint::fingerprint(&self.params));
            if !keys.is_empty() {
                return Err(SimError::SceneChanged { checkpoint: path, keys });
            }
            self.fluid.restore_state(state)?;
            self.import_particle_state(&path, extra)?;
            self.diagnostics = header.diagnostics.clone();
            self.dt_scale = header.dt_scale;
            next_out = header.next_history;
            last_row = header.last_history_step;
            marks = header.marks.clone();
            self.stages = StageTimes(marks.stages.clone());
            eprintln!("resuming from {} (step {}, t = {})", path.display(), header.step, header.time);
            for h in hists.iter_mut() {
                let len = marks.history_bytes.get(&h.name).copied();
                h.reopen(len).map_err(io(&h.path))?;
            }
        } else {
            for h in hists.iter_mut() {
                h.create().map_err(io(&h.path))?;
            }
        }
        let start = std::time::Instant::now();
        let wall_before = marks.wall_seconds;
        let mut last_ckpt = std::time::Instant::now();
        let interval = self.params.output_interval;
        let every = self.params.output_every_steps;
        let checkpoints = self.params.checkpoint_every_steps.is_some() || self.params.checkpoint_every_seconds.is_some();
        let mut steady = self.params.steady.map(monitor::SteadyMonitor::new);
        if let (Some(m), Some(state)) = (steady.as_mut(), marks.steady.as_ref()) {
            m.restore(state);
        }
        let mut steady_reached = steady.as_ref().is_some_and(|m| m.reached());
        // |∇·u| after the last step (None before the first step of this segment).
        let mut last_div: Option<f64> = None;
        let observe = |sim: &mut Self, info: Option<&StepInfo>, observer: &mut Observer<'_, Self>| {
            let clock = std::time::Instant::now();
            let r = observer(sim, info).map_err(|e| SimError::Output { step: sim.fluid.step_count, time: sim.fluid.time, source: e });
            sim.stages.add("output", clock.elapsed().as_secs_f64());
            r
        };
        // History rows up to here on disk, and where the run stands, before a checkpoint.
        let update_marks = |sim: &Self, marks: &mut checkpoint::RunMarks, hists: &mut [History], steady: Option<&monitor::SteadyMonitor>| -> Result<(), SimError> {
            marks.steady = steady.map(|m| m.state());
            for h in hists.iter_mut() {
                let len = h.flush().map_err(io(&h.path))?;
                marks.history_bytes.insert(h.name.clone(), len);
            }
            marks.wall_seconds = wall_before + start.elapsed().as_secs_f64();
            marks.stages = sim.stages.0.clone();
            Ok(())
        };
        observe(self, None, &mut observer)?;
        if !resume && checkpoints {
            // A checkpoint of the start, so that a guard stop always has one to resume from.
            update_marks(self, &mut marks, hists.as_mut_slice(), steady.as_ref())?;
            self.write_checkpoint(&ckpt_dir, next_out, last_row, &marks)?;
        }
        loop {
            let t = self.fluid.time;
            let due = interval.is_none_or(|_| t >= next_out - 1e-12) && every.is_none_or(|n| self.fluid.step_count.is_multiple_of(n));
            if last_row != Some(self.fluid.step_count) && (due || steady_reached) {
                last_row = Some(self.fluid.step_count);
                // The divergence of a state a step produced was taken into the diagnostics
                // after that step; the initial state's (which may be unprojected, e.g. an inflow
                // face against fluid at rest) is shown in the row but is not the run's.
                let div = last_div.unwrap_or_else(|| self.fluid.max_divergence());
                let mean: String = self.mean_velocity()[..D::N].iter().map(|m| format!(",{m:.12e}")).collect();
                let (last_dt, last_cfl) = (marks.last_dt, marks.last_cfl);
                let (ke, step) = (self.kinetic_energy(), self.fluid.step_count);
                let h = &mut hists[0];
                writeln!(h.writer(), "{t:.9e},{step},{last_dt:.6e},{ke:.12e},{div:.3e},{last_cfl:.4}{mean}").map_err(io(&h.path))?;
                if let (Some(h), Some(p)) = (hists.get_mut(1), self.particles.as_ref()) {
                    p.write_history(h.writer(), t).map_err(io(&h.path))?;
                }
                if let Some(i) = interval {
                    while next_out <= t + 1e-12 {
                        next_out += i;
                    }
                }
            }
            let done = steady_reached
                || match (end_time, end_steps) {
                    (Some(e), _) => t >= e - 1e-12 * e.abs().max(1.0),
                    (_, Some(s)) => self.fluid.step_count >= s,
                    _ => true,
                };
            if done {
                break;
            }
            let dt = self.next_dt(end_time);
            if checkpoints && self.params.retries > 0 {
                // The guard may write a checkpoint: the history rows it covers must be on disk.
                update_marks(self, &mut marks, hists.as_mut_slice(), steady.as_ref())?;
            }
            let info = self.step_guarded(dt, checkpoints.then_some((ckpt_dir.as_path(), next_out, last_row, &marks)))?;
            marks.last_cfl = info.cfl;
            marks.last_dt = info.dt;
            let div = self.fluid.max_divergence();
            self.diagnostics.max_divergence = self.diagnostics.max_divergence.max(div);
            last_div = Some(div);
            if let Some(m) = steady.as_mut() {
                let rms = (2.0 * self.kinetic_energy() / self.fluid.grid.cell_volume() / self.fluid.grid.num_cells() as f64).sqrt();
                let input = monitor::SteadyInput {
                    mean: self.mean_velocity(),
                    rms,
                    particles: self.particles.as_ref(),
                    fluid_density: self.params.fluid.density,
                    gravity: self.params.gravity,
                };
                steady_reached = m.update(&input, info.dt);
            }
            observe(self, Some(&info), &mut observer)?;
            // Ranks agree on both (a signal or the wall clock may reach one rank first): the
            // checkpoint gathers from every rank.
            let stop = self.fluid.any_rank(self.stop.as_ref().is_some_and(|s| s.load(Ordering::SeqCst)));
            let due = self.params.checkpoint_every_steps.is_some_and(|n| info.step % n == 0)
                || self.fluid.any_rank(self.params.checkpoint_every_seconds.is_some_and(|s| last_ckpt.elapsed().as_secs_f64() >= s));
            if due || stop {
                update_marks(self, &mut marks, hists.as_mut_slice(), steady.as_ref())?;
                let path = self.write_checkpoint(&ckpt_dir, next_out, last_row, &marks)?;
                last_ckpt = std::time::Instant::now();
                // The summary so far, beside the checkpoint (complete: false).
                let mut partial = RunSummary::new(self, self.fluid.step_count, marks.wall_seconds);
                partial.complete = false;
                partial.write(&out.join("summary.json")).map_err(io(&out.join("summary.json")))?;
                if stop {
                    return Err(SimError::Interrupted { step: self.fluid.step_count, time: self.fluid.time, checkpoint: path });
                }
            }
        }
        update_marks(self, &mut marks, hists.as_mut_slice(), steady.as_ref())?;
        if checkpoints {
            self.write_checkpoint(&ckpt_dir, next_out, last_row, &marks)?;
        }
        let mut summary = RunSummary::new(self, self.fluid.step_count, marks.wall_seconds);
        summary.steady = steady.map(|m| SteadyReport { tolerance: m.tolerance(), reached: steady_reached, last_rate: m.last_rate });
        summary.write(&out.join("summary.json")).map_err(io(&out.join("summary.json")))?;
        Ok(summary)
    }
}

/// A history CSV of the run, appended to as the run goes.
struct History {
    /// File name in the output folder (the key of its length in the checkpoints).
    name: String,
    path: PathBuf,
    header: String,
    w: Option<std::io::BufWriter<std::fs::File>>,
}

impl History {
    fn new(out: &Path, name: &str, header: String) -> Self {
        Self { name: name.to_string(), path: out.join(name), header, w: None }
    }

    fn writer(&mut self) -> &mut std::io::BufWriter<std::fs::File> {
        self.w.as_mut().expect("history opened before the first row")
    }

    /// A new file with its header line.
    fn create(&mut self) -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(std::fs::File::create(&self.path)?);
        writeln!(w, "{}", self.header)?;
        self.w = Some(w);
        Ok(())
    }

    /// Cut the file back to `len` bytes (its length at the checkpoint resumed from), and open it
    /// for appending. The kept part must end with a complete row.
    fn reopen(&mut self, len: Option<u64>) -> std::io::Result<()> {
        let Some(len) = len else { return self.create() };
        let bad = |what: String| std::io::Error::other(format!("cannot continue the history from the checkpoint: {what}"));
        let f = std::fs::OpenOptions::new().read(true).write(true).open(&self.path).map_err(|e| bad(e.to_string()))?;
        let have = f.metadata()?.len();
        if have < len {
            return Err(bad(format!("the file has {have} bytes, the checkpoint was taken at {len} (was it replaced?)")));
        }
        f.set_len(len)?;
        f.sync_all()?;
        let text = std::fs::read(&self.path)?;
        if !text.starts_with(format!("{}\n", self.header).as_bytes()) || text.last() != Some(&b'\n') {
            return Err(bad("its kept part does not start with the expected header or ends in a torn row".into()));
        }
        self.w = Some(std::io::BufWriter::new(std::fs::OpenOptions::new().append(true).open(&self.path)?));
        Ok(())
    }

    /// Flush the rows written so far; returns the file's length.
    fn flush(&mut self) -> std::io::Result<u64> {
        let w = self.writer();
        w.flush()?;
        Ok(w.get_ref().metadata()?.len())
    }
}

/// Remove the atomic writer's temporary files that a kill left in `dir` and its sub-folders
/// (down to `depth` levels).
fn remove_temporaries(dir: &Path, depth: usize) {
    checkpoint::remove_temporaries(dir);
    if depth == 0 {
        return;
    }
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                remove_temporaries(&e.path(), depth - 1);
            }
        }
    }
}
