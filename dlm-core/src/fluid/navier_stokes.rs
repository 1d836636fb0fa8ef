//! The fluid time step (see the module doc of `fluid` for the equations).

use super::bc::{BcEval, Ghost, for_each_on_plane};
use super::ops::{
    RhsCoefficients, divergence_and_scaled, divergence_to_center, explicit_rhs, for_unknown_faces,
    gradient_at_face, project_component, unknown_range,
};
use super::{FluidParams, VelocityField};
use crate::grid::{Boundaries, FaceBc, MacGrid, Side};
use crate::solver::{
    AUTO_MAX_PIPELINE_BYTES, AUTO_MAX_SWEEPS, AxisBc, AxisSpec, HelmholtzMethod, Location, RELAX_TOL, RelaxSolver, SolveError, SolveLayout,
    SlabTransformSolver, SolveInfo, TransformSolver,
};
use dem_collisions::Dim;
use rayon::prelude::*;
use serde::Serialize;

/// A failed fluid step, named by its physical cause.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    /// A linear solve failed or missed its tolerance.
    #[error("{stage} solve failed at step {step} (t = {time:.6e}): {source}")]
    Solve {
        /// Stage name.
        stage: &'static str,
        /// Step number.
        step: u64,
        /// Time at the start of the step.
        time: f64,
        /// Cause.
        #[source]
        source: SolveError,
    },
    /// A non-finite velocity appeared.
    #[error("non-finite velocity component {component} at face {face:?} after step {step} (t = {time:.6e})")]
    NonFinite {
        /// Velocity component.
        component: usize,
        /// Face index.
        face: [usize; 3],
        /// Step number.
        step: u64,
        /// Time after the step.
        time: f64,
    },
    /// An axis is periodic on one face only.
    #[error("invalid fluid set-up: axis {axis}: periodic on one face only; set both faces periodic")]
    PeriodicOneFace {
        /// Axis (0 = x).
        axis: usize,
    },
    /// An axis has fewer than two cells.
    #[error("invalid fluid set-up: axis {axis}: at least 2 cells needed, got {cells}")]
    TooFewCells {
        /// Axis (0 = x).
        axis: usize,
        /// Cells along it.
        cells: usize,
    },
    /// A linear solver could not be planned for the grid and boundary conditions.
    #[error("invalid fluid set-up: {source}")]
    SolverSetup {
        /// Cause.
        #[source]
        source: SolveError,
    },
    /// A checkpoint array does not fit this grid.
    #[error("invalid fluid set-up: checkpoint {what} has {got} values, the grid needs {expected}")]
    CheckpointLength {
        /// Which array.
        what: FluidArray,
        /// Values the grid needs.
        expected: usize,
        /// Values in the checkpoint.
        got: usize,
    },
}

impl StepError {
    /// Whether the set-up (grid, boundary conditions, restored state) is at fault, rather than
    /// the state reached by a step.
    pub fn is_setup(&self) -> bool {
        matches!(
            self,
            StepError::PeriodicOneFace { .. }
                | StepError::TooFewCells { .. }
                | StepError::SolverSetup { .. }
                | StepError::CheckpointLength { .. }
        )
    }
}

/// A fluid array of a checkpoint ([`FluidState`]), as named in errors.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum FluidArray {
    /// Face velocity, by component.
    Velocity(usize),
    /// Advection term of the previous step, by component.
    AdvectionTerm(usize),
    /// Pressure.
    Pressure,
}

impl std::fmt::Display for FluidArray {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FluidArray::Velocity(c) => write!(f, "velocity component {c}"),
            FluidArray::AdvectionTerm(c) => write!(f, "advection term component {c}"),
            FluidArray::Pressure => write!(f, "pressure"),
        }
    }
}

/// What one fluid step did.
#[derive(Copy, Clone, Debug, Default, Serialize)]
pub struct FluidStepInfo {
    /// Seconds in advection + right-hand side assembly.
    pub advection_seconds: f64,
    /// Seconds in the viscous (Helmholtz) solves.
    pub viscous_seconds: f64,
    /// Seconds in the projection.
    pub projection_seconds: f64,
    /// Largest relative residual of the step's linear solves, when verified (relaxation
    /// solves always report theirs).
    pub max_solve_residual: Option<f64>,
    /// Sweeps of the viscous solves done by relaxation (largest over the components), `None`
    /// when all were transform solves.
    pub viscous_sweeps: Option<usize>,
    /// Seconds in the end-of-step checks (non-finite values).
    pub guard_seconds: f64,
}

/// max |v| over `a` and whether every value is finite, in one chunked parallel pass (the
/// maximum is order-independent, so the result does not depend on the thread count).
fn scan(a: &[f64]) -> (f64, bool) {
    a.par_chunks(8192)
        .map(|c| c.iter().fold((0.0f64, true), |(m, f), v| (m.max(v.abs()), f && v.is_finite())))
        .reduce(|| (0.0, true), |x, y| (x.0.max(y.0), x.1 && y.1))
}

/// Everything the next fluid step reads besides the set-up: restoring it continues a run
/// bitwise (checkpoints).
#[derive(Clone, Debug, PartialEq)]
pub struct FluidState {
    /// Simulated time.
    pub time: f64,
    /// Steps taken.
    pub step_count: u64,
    /// Previous step size (Adams–Bashforth needs it).
    pub dt_prev: Option<f64>,
    /// Face velocity.
    pub u: [Vec<f64>; 3],
    /// Advection term of the previous step.
    pub n_old: [Vec<f64>; 3],
    /// Pressure.
    pub p: Vec<f64>,
}

/// A space- and time-dependent body force `f(component, x, t)` (acceleration), e.g. the
/// source of a manufactured solution. Evaluated at face centres and `t + Δt/2`.
pub type Forcing = std::sync::Arc<dyn Fn(usize, [f64; 3], f64) -> f64 + Send + Sync>;

/// Incompressible Navier–Stokes on a fixed MAC grid with direct transform solves.
pub struct NavierStokes<D: Dim> {
    /// Optional forcing in addition to `params.body_force`.
    pub forcing: Option<Forcing>,
    /// Sparse forcing for the next step only: `(flat face index, acceleration)` per component,
    /// added to the right-hand side at those faces (e.g. a particle multiplier); the cost is
    /// proportional to the number of entries. Cleared by each step.
    pub face_forcing: [Vec<(usize, f64)>; 3],
    /// The grid.
    pub grid: MacGrid<D>,
    /// Boundary evaluation (conditions and ghost rules).
    pub bc: BcEval<D>,
    /// Fluid constants.
    pub params: FluidParams,
    /// Face velocity at `time`.
    pub vel: VelocityField,
    /// Kinematic pressure (reduced, see the module doc) at `time − Δt/2`.
    pub p: Vec<f64>,
    /// Simulated time.
    pub time: f64,
    /// Steps taken.
    pub step_count: u64,
    /// Verify every linear solve's residual (costs one operator application per solve).
    pub verify_solves: bool,
    /// How the viscous Helmholtz solves are done (`[solver] viscous`).
    pub viscous_method: HelmholtzMethod,
    /// Relative-residual tolerance of relaxation solves (`[solver] tolerance`).
    pub relax_tol: f64,
    ustar: [Vec<f64>; 3],
    n_old: [Vec<f64>; 3],
    n_new: [Vec<f64>; 3],
    phi: Vec<f64>,
    div: Vec<f64>,
    dt_prev: Option<f64>,
    /// max |u_a| per component of the current velocity (NaN when unknown).
    max_abs: [f64; 3],
    helmholtz: Vec<TransformSolver>,
    relax: Vec<RelaxSolver>,
    poisson: TransformSolver,
    /// The transform solves split among ranks ([`Self::distribute`]); `None` on one rank.
    slabs: Option<SlabSolves>,
}

/// The transform solves of a [`NavierStokes`] on several ranks (`crate::parallel`).
struct SlabSolves {
    helmholtz: Vec<SlabTransformSolver>,
    poisson: SlabTransformSolver,
}

fn axis_bc(g: Ghost) -> AxisBc {
    match g {
        Ghost::PeriodicCenter | Ghost::PeriodicNode => AxisBc::Periodic,
        Ghost::MirrorCenter | Ghost::MirrorNode => AxisBc::Neumann,
        Ghost::DirichletCenter | Ghost::KnownNode => AxisBc::Dirichlet,
    }
}

impl<D: Dim> NavierStokes<D> {
    /// Build the solver at rest (u = 0, p = 0, t = 0); plans the transforms once.
    pub fn new(grid: MacGrid<D>, bcs: Boundaries, params: FluidParams) -> Result<Self, StepError> {
        for a in 0..D::N {
            let per = [&bcs.faces[a][0], &bcs.faces[a][1]].map(|f| matches!(f, FaceBc::Periodic));
            if per[0] != per[1] {
                return Err(StepError::PeriodicOneFace { axis: a });
            }
            if grid.n[a] < 2 {
                return Err(StepError::TooFewCells { axis: a, cells: grid.n[a] });
            }
        }
        let bc = BcEval::new(&grid, &bcs);
        let setup = |source: SolveError| StepError::SolverSetup { source };
        let mut helmholtz = Vec::new();
        let mut relax = Vec::new();
        for c in 0..D::N {
            let mut axes = [AxisSpec { location: Location::Center, lo: AxisBc::Neumann, hi: AxisBc::Neumann }; 3];
            for b in 0..D::N {
                let r = bc.rules[c][b];
                axes[b] = AxisSpec {
                    location: if b == c { Location::Node } else { Location::Center },
                    lo: axis_bc(r[0]),
                    hi: axis_bc(r[1]),
                };
            }
            let layout = SolveLayout {
                dims: grid.face_dims(c),
                sub: [unknown_range(&bc, c, 0), unknown_range(&bc, c, 1), unknown_range(&bc, c, 2)],
                ndim: D::N,
                h: grid.h,
                axes,
            };
            relax.push(RelaxSolver::new(layout.clone()).map_err(setup)?);
            helmholtz.push(TransformSolver::new(layout).map_err(setup)?);
        }
        let mut axes = [AxisSpec { location: Location::Center, lo: AxisBc::Neumann, hi: AxisBc::Neumann }; 3];
        for a in 0..D::N {
            let f = |s: usize| match &bcs.faces[a][s] {
                FaceBc::Periodic => AxisBc::Periodic,
                FaceBc::Outflow => AxisBc::Dirichlet,
                _ => AxisBc::Neumann,
            };
            axes[a] = AxisSpec { location: Location::Center, lo: f(0), hi: f(1) };
        }
        let layout = SolveLayout { dims: grid.n, sub: [0..grid.n[0], 0..grid.n[1], 0..grid.n[2]], ndim: D::N, h: grid.h, axes };
        let poisson = TransformSolver::new(layout).map_err(setup)?;
        let faces = |a: usize| if a < D::N { vec![0.0; grid.num_faces(a)] } else { Vec::new() };
        let arrays = || [faces(0), faces(1), faces(2)];
        let nc = grid.num_cells();
        let mut s = Self {
            forcing: None,
            face_forcing: Default::default(),
            bc,
            params,
            vel: VelocityField { u: arrays() },
            p: vec![0.0; nc],
            time: 0.0,
            step_count: 0,
            verify_solves: true,
            viscous_method: HelmholtzMethod::Auto,
            relax_tol: RELAX_TOL,
            ustar: arrays(),
            n_old: arrays(),
            n_new: arrays(),
            phi: vec![0.0; nc],
            div: vec![0.0; nc],
            dt_prev: None,
            max_abs: [f64::NAN; 3],
            helmholtz,
            relax,
            poisson,
            slabs: None,
            grid,
        };
        s.bc.apply_boundary_nodes(&mut s.vel.u, 0.0);
        Ok(s)
    }

    /// Set the velocity from a function of position (component, x) and project it onto
    /// divergence-free fields; boundary nodes take their prescribed values at the current time.
    pub fn set_velocity(&mut self, f: impl Fn(usize, [f64; 3]) -> f64 + Sync) -> Result<(), StepError> {
        for c in 0..D::N {
            let g = &self.grid;
            let dims = g.face_dims(c);
            self.vel.u[c].par_iter_mut().enumerate().for_each(|(q, v)| {
                let idx = MacGrid::<D>::unidx(dims, q);
                *v = f(c, g.face_center(c, idx));
            });
        }
        self.bc.apply_boundary_nodes(&mut self.vel.u, self.time);
        self.dt_prev = None;
        self.velocity_changed();
        Ok(())
    }

    /// Make the current velocity discretely divergence-free (one Poisson solve), leaving
    /// the pressure unchanged.
    pub fn project_velocity(&mut self) -> Result<(), StepError> {
        divergence_to_center(&self.grid, &self.vel.u, &mut self.div);
        // −Δφ = −∇·u (β = 1 keeps the operator positive semi-definite).
        self.phi.iter_mut().zip(&self.div).for_each(|(p, d)| *p = -d);
        self.solve_poisson()
            .map_err(|e| StepError::Solve { stage: "projection", step: self.step_count, time: self.time, source: e })?;
        for c in 0..D::N {
            let (bc, phi) = (&self.bc, &self.phi);
            for_unknown_faces(bc, c, &mut self.vel.u[c], |idx, v| *v -= gradient_at_face(bc, phi, c, idx));
        }
        self.bc.apply_boundary_nodes(&mut self.vel.u, self.time);
        self.velocity_changed();
        Ok(())
    }

    /// The state a checkpoint must hold.
    pub fn save_state(&self) -> FluidState {
        FluidState {
            time: self.time,
            step_count: self.step_count,
            dt_prev: self.dt_prev,
            u: self.vel.u.clone(),
            n_old: self.n_old.clone(),
            p: self.p.clone(),
        }
    }

    /// As [`Self::save_state`], into `s`, reusing its arrays (no allocation once they have the
    /// grid's sizes).
    pub fn save_state_into(&self, s: &mut FluidState) {
        s.time = self.time;
        s.step_count = self.step_count;
        s.dt_prev = self.dt_prev;
        for c in 0..3 {
            s.u[c].clone_from(&self.vel.u[c]);
            s.n_old[c].clone_from(&self.n_old[c]);
        }
        s.p.clone_from(&self.p);
    }

    /// Restore a saved state; the array sizes must match this grid.
    pub fn restore_state(&mut self, s: FluidState) -> Result<(), StepError> {
        let check = |what: FluidArray, got: &[f64], need: &[f64]| {
            if got.len() == need.len() {
                Ok(())
            } else {
                Err(StepError::CheckpointLength { what, expected: need.len(), got: got.len() })
            }
        };
        for c in 0..3 {
            check(FluidArray::Velocity(c), &s.u[c], &self.vel.u[c])?;
            check(FluidArray::AdvectionTerm(c), &s.n_old[c], &self.n_old[c])?;
        }
        check(FluidArray::Pressure, &s.p, &self.p)?;
        self.time = s.time;
        self.step_count = s.step_count;
        self.dt_prev = s.dt_prev;
        self.vel.u = s.u;
        self.n_old = s.n_old;
        self.p = s.p;
        self.velocity_changed();
        Ok(())
    }

    /// Largest |∇·u| over the cells (1/s).
    pub fn max_divergence(&mut self) -> f64 {
        divergence_to_center(&self.grid, &self.vel.u, &mut self.div);
        self.div.par_iter().map(|v| v.abs()).reduce(|| 0.0, f64::max)
    }

    /// Largest Courant number Δt Σₐ max|u_a| / h for a step `dt` (uses the maxima found by
    /// the end-of-step scan; recomputed when the velocity was set from outside).
    pub fn cfl(&self, dt: f64) -> f64 {
        (0..D::N)
            .map(|a| if self.max_abs[a].is_nan() { scan(&self.vel.u[a]).0 } else { self.max_abs[a] })
            .sum::<f64>()
            * dt
            / self.grid.h
    }

    /// Split the transform solves (projection, viscous) among the ranks of `comm`
    /// (`crate::parallel`); every rank keeps the whole fields and must take the same steps.
    /// More ranks than unknowns along a split axis is [`StepError::SolverSetup`].
    pub fn distribute(&mut self, comm: std::sync::Arc<dyn crate::parallel::Comm>) -> Result<(), StepError> {
        let setup = |source: SolveError| StepError::SolverSetup { source };
        let helmholtz = self
            .helmholtz
            .iter()
            .map(|h| SlabTransformSolver::new(h.layout().clone(), comm.clone()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(setup)?;
        let poisson = SlabTransformSolver::new(self.poisson.layout().clone(), comm).map_err(setup)?;
        self.slabs = Some(SlabSolves { helmholtz, poisson });
        Ok(())
    }

    /// `−Δφ = rhs` in `phi`, on one rank or split among several.
    fn solve_poisson(&mut self) -> Result<SolveInfo, SolveError> {
        match &mut self.slabs {
            Some(s) => s.poisson.solve(&mut self.phi, 0.0, 1.0, self.verify_solves),
            None => self.poisson.solve(&mut self.phi, 0.0, 1.0, self.verify_solves),
        }
    }

    /// Mark the cached velocity maxima stale (after the velocity was changed from outside).
    pub fn velocity_changed(&mut self) {
        self.max_abs = [f64::NAN; 3];
    }

    /// Advance by `dt` (see the module doc for the three stages).
    pub fn step(&mut self, dt: f64) -> Result<FluidStepInfo, StepError> {
        let mut info = FluidStepInfo::default();
        let t0 = self.time;
        let t1 = t0 + dt;
        let nu = self.params.viscosity;
        let beta = 0.5 * nu * dt;
        let r = self.dt_prev.map(|p| dt / p);
        let (ab_new, ab_old) = match r {
            Some(r) => (1.0 + 0.5 * r, -0.5 * r),
            None => (1.0, 0.0),
        };
        let h2 = self.grid.h * self.grid.h;
        let mut max_res: Option<f64> = None;
        let mut note = |r: Option<f64>| {
            if let Some(r) = r {
                max_res = Some(max_res.map_or(r, |m: f64| m.max(r)));
            }
        };

        // 1. advection and explicit right-hand side
        let clock = std::time::Instant::now();
        for c in 0..D::N {
            let coeffs = RhsCoefficients { t: t0, dt, ab_new, ab_old, beta, force: self.params.body_force[c] };
            let (grid, th) = (&self.grid, t0 + 0.5 * dt);
            let extra = self.forcing.as_ref().map(|g| move |idx: [usize; 3]| g(c, grid.face_center(c, idx), th));
            explicit_rhs(
                &self.bc,
                &self.vel.u,
                &self.p,
                &self.n_old[c],
                c,
                coeffs,
                extra.as_ref().map(|e| e as &(dyn Fn([usize; 3]) -> f64 + Sync)),
                &mut self.n_new[c],
                &mut self.ustar[c],
            );
        }
        for c in 0..D::N {
            let r = [unknown_range(&self.bc, c, 0), unknown_range(&self.bc, c, 1), unknown_range(&self.bc, c, 2)];
            let dims = self.grid.face_dims(c);
            for &(q, acc) in &self.face_forcing[c] {
                let idx = MacGrid::<D>::unidx(dims, q);
                if (0..3).all(|d| r[d].contains(&idx[d])) {
                    self.ustar[c][q] += dt * acc;
                }
            }
            self.face_forcing[c].clear();
        }
        std::mem::swap(&mut self.n_old, &mut self.n_new);
        info.advection_seconds = clock.elapsed().as_secs_f64();

        // 2. viscous step: boundary values at t^{n+1}, lifted into the right-hand side
        let clock = std::time::Instant::now();
        self.bc.apply_boundary_nodes(&mut self.ustar, t1);
        for c in 0..D::N {
            self.lift_boundary(c, t1, beta / h2);
            let err = |e| StepError::Solve { stage: "viscous", step: self.step_count, time: t0, source: e };
            let res = match self.viscous_sweeps(c, beta).map_err(err)? {
                Some(k) => {
                    info.viscous_sweeps = Some(info.viscous_sweeps.map_or(k, |m: usize| m.max(k)));
                    self.relax[c].solve(&mut self.ustar[c], 1.0, beta, k, self.relax_tol)
                }
                None => match &mut self.slabs {
                    Some(s) => s.helmholtz[c].solve(&mut self.ustar[c], 1.0, beta, self.verify_solves),
                    None => self.helmholtz[c].solve(&mut self.ustar[c], 1.0, beta, self.verify_solves),
                },
            }
            .map_err(err)?;
            note(res.residual);
        }
        // The solves leave the prescribed nodes as set above; only the periodic copies change.
        self.bc.copy_periodic_nodes(&mut self.ustar);
        info.viscous_seconds = clock.elapsed().as_secs_f64();

        // 3. projection
        let clock = std::time::Instant::now();
        // −Δφ = −∇·u*/Δt (β = 1 keeps the operator positive semi-definite), in the pass that
        // computes ∇·u*.
        divergence_and_scaled(
            &self.grid,
            &self.ustar,
            &mut self.div,
            &mut self.phi,
            -(1.0 / dt),
        );
        let res = self
            .solve_poisson()
            .map_err(|e| StepError::Solve { stage: "projection", step: self.step_count, time: t0, source: e })?;
        note(res.residual);
        // The end-of-step scan (max |u_a| for the CFL number, non-finite values) is fused
        // into the velocity update; the prescribed entries are scanned after they are set.
        let mut scans = [(0.0, true); 3];
        for c in 0..D::N {
            scans[c] = project_component(
                &self.bc,
                &self.ustar[c],
                &self.phi,
                c,
                dt,
                &mut self.vel.u[c],
            );
        }
        // The non-unknown entries are the prescribed nodes (scanned as they are written) and
        // the periodic copies of face 0 (an unknown, scanned above).
        let written = self.bc.apply_boundary_nodes(&mut self.vel.u, t1);
        for c in 0..D::N {
            let (m, f) = written[c];
            scans[c] = (scans[c].0.max(m), scans[c].1 && f);
        }
        let half_nu = 0.5 * nu;
        self.p
            .par_iter_mut()
            .zip(self.phi.par_iter().zip(self.div.par_iter()))
            .for_each(|(p, (f, d))| *p += f - half_nu * d);
        info.projection_seconds = clock.elapsed().as_secs_f64();
        info.max_solve_residual = max_res;

        self.time = t1;
        self.step_count += 1;
        self.dt_prev = Some(dt);
        let clock = std::time::Instant::now();
        self.check_finite(scans)?;
        info.guard_seconds = clock.elapsed().as_secs_f64();
        Ok(info)
    }

    /// The relaxation sweeps for the viscous solve of component `c` at `β = νΔt/2`, or `None`
    /// for the transform solve (`viscous_method`; `Auto` takes relaxation up to
    /// [`AUTO_MAX_SWEEPS`] while its pipeline fits [`AUTO_MAX_PIPELINE_BYTES`]).
    fn viscous_sweeps(&self, c: usize, beta: f64) -> Result<Option<usize>, SolveError> {
        let k = self.relax[c].sweeps_for(1.0, beta, self.relax_tol);
        match self.viscous_method {
            HelmholtzMethod::Transform => Ok(None),
            HelmholtzMethod::Auto => Ok(k.filter(|&k| {
                k <= AUTO_MAX_SWEEPS && self.relax[c].pipeline_bytes(k) <= AUTO_MAX_PIPELINE_BYTES
            })),
            HelmholtzMethod::Relaxation => match k {
                Some(k) => Ok(Some(k)),
                None => Err(SolveError::Unsuitable(format!(
                    "relaxation (solver.viscous = \"relaxation\") would need more than {} sweeps for tolerance {:e} \
                     (nu*dt/h^2 = {:.3e}); use \"auto\" or \"transform\"",
                    crate::solver::relax::MAX_SWEEPS,
                    self.relax_tol,
                    2.0 * beta / (self.grid.h * self.grid.h)
                ))),
            },
        }
    }

    /// Fold the prescribed boundary values of component `c` at time `t` into the unknowns
    /// next to Dirichlet sides: `+ β/h² · (2g)` for a face value half a cell away, `+ β/h² · g`
    /// for a prescribed boundary node. `scale` is β/h².
    fn lift_boundary(&mut self, c: usize, t: f64, scale: f64) {
        let dims = self.grid.face_dims(c);
        let sub = [unknown_range(&self.bc, c, 0), unknown_range(&self.bc, c, 1), unknown_range(&self.bc, c, 2)];
        let ustar = &mut self.ustar[c];
        for b in 0..D::N {
            for s in 0..2 {
                let rule = self.bc.rules[c][b][s];
                if !matches!(rule, Ghost::DirichletCenter | Ghost::KnownNode) {
                    continue;
                }
                // A wall's tangential velocity 0 lifts nothing (adding 0 would only turn −0 into +0).
                let side = if s == 0 { Side::Lo } else { Side::Hi };
                if rule == Ghost::DirichletCenter
                    && matches!(self.bc.bcs.face(b, side), FaceBc::Wall { velocity } if velocity[c] == 0.0)
                {
                    continue;
                }
                // Nor does a wall's normal velocity, which is always 0.
                if rule == Ghost::KnownNode && matches!(self.bc.bcs.face(b, side), FaceBc::Wall { .. }) {
                    continue;
                }
                let at = if s == 0 { sub[b].start } else { sub[b].end - 1 };
                let mut adds = Vec::new();
                for_each_on_plane(dims, b, at, |idx, q| {
                    if (0..3).any(|d| d != b && !sub[d].contains(&idx[d])) {
                        return;
                    }
                    let v = if rule == Ghost::KnownNode {
                        let mut bi = idx;
                        bi[b] = if s == 0 { at - 1 } else { at + 1 };
                        ustar[MacGrid::<D>::idx(dims, bi[0], bi[1], bi[2])]
                    } else {
                        let mut x = self.bc.position(c, [idx[0] as isize, idx[1] as isize, idx[2] as isize]);
                        x[b] = self.grid.origin[b] + if s == 0 { 0.0 } else { self.grid.length(b) };
                        2.0 * self.bc.boundary_velocity(b, side, c, x, t)
                    };
                    adds.push((q, v));
                });
                for (q, v) in adds {
                    ustar[q] += scale * v;
                }
            }
        }
    }

    /// Record the maxima of the end-of-step scan (`scans[c]` = max |u_c| over the whole
    /// array and whether it is all finite) and name the first non-finite value, if any.
    fn check_finite(&mut self, scans: [(f64, bool); 3]) -> Result<(), StepError> {
        for c in 0..D::N {
            let (m, finite) = scans[c];
            self.max_abs[c] = m;
            if !finite {
                let q = self.vel.u[c].iter().position(|v| !v.is_finite()).expect("scan found one");
                return Err(StepError::NonFinite {
                    component: c,
                    face: MacGrid::<D>::unidx(self.grid.face_dims(c), q),
                    step: self.step_count,
                    time: self.time,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::InflowProfile;
    use dem_collisions::{D2, D3};

    /// A box with a moving lid (y-hi), and a ramped parabolic inflow/outflow channel along y
    /// that is periodic in x.
    fn lid_and_channel() -> (Boundaries, Boundaries) {
        let mut lid = Boundaries::closed();
        lid.faces[1][1] = FaceBc::Wall { velocity: [1.0, 0.0, 0.5] };
        let mut flow = Boundaries::closed();
        flow.faces[1] = [
            FaceBc::Inflow { velocity: [0.0, 3.0, 0.0], profile: InflowProfile::Parabolic, ramp: Some(0.01) },
            FaceBc::Outflow,
        ];
        flow.faces[0] = [FaceBc::Periodic, FaceBc::Periodic];
        (lid, flow)
    }

    /// Law: after a step, the velocity maxima kept for the CFL number (fused into the
    /// projection and the scan of the prescribed planes) equal a full scan of each component
    /// exactly, for boxes with a lid, inflow/outflow (ramped inflow nodes are the maximum at
    /// first) and periodic axes.
    fn check<D: Dim>() {
        let (lid, flow) = lid_and_channel();
        for bcs in [lid, flow, Boundaries::periodic()] {
            let grid = MacGrid::<D>::new(&[12, 9, 7], 0.1, &[0.0; 3]);
            let params = FluidParams { density: 1.0, viscosity: 0.05, body_force: [0.3, 0.0, 0.0] };
            let mut ns = NavierStokes::new(grid, bcs, params).unwrap();
            ns.set_velocity(|c, x| (1.0 + c as f64) * (3.0 * x[0]).sin() * (2.0 * x[1]).cos()).unwrap();
            for _ in 0..3 {
                ns.step(0.01).unwrap();
                for c in 0..D::N {
                    let full = scan(&ns.vel.u[c]).0;
                    assert_eq!(ns.max_abs[c].to_bits(), full.to_bits(), "component {c}: {} vs {full}", ns.max_abs[c]);
                }
            }
        }
    }

    #[test]
    fn fused_scan_equals_full_scan_2d() {
        check::<D2>();
    }

    #[test]
    fn fused_scan_equals_full_scan_3d() {
        check::<D3>();
    }

    /// Law: steps whose viscous solves are done by relaxation (forced, and chosen by `Auto` at
    /// small νΔt/h²) give the same velocity and pressure as steps with transform solves, to
    /// 1e-11 relative (the relaxation tolerance is 1e-13 per solve), for a lid-driven box,
    /// a ramped parabolic inflow/outflow channel with a periodic axis, the bench's
    /// inflow/outflow box with walls, and a fully periodic box; 2D and 3D.
    fn relaxation_agrees<D: Dim>() {
        let (lid, flow) = lid_and_channel();
        let mut bench = Boundaries::closed();
        let last = D::N - 1;
        let mut v = [0.0; 3];
        v[last] = 5.0;
        bench.faces[last] = [FaceBc::Inflow { velocity: v, profile: InflowProfile::Uniform, ramp: Some(0.02) }, FaceBc::Outflow];
        for (k, bcs) in [lid, flow, bench, Boundaries::periodic()].into_iter().enumerate() {
            let run = |method: HelmholtzMethod, nu: f64| {
                let grid = MacGrid::<D>::new(&[10, 13, 40], 0.1, &[0.0; 3]);
                let params = FluidParams { density: 1.0, viscosity: nu, body_force: [0.3, 0.0, 0.0] };
                let mut ns = NavierStokes::new(grid, bcs.clone(), params).unwrap();
                ns.viscous_method = method;
                ns.set_velocity(|c, x| (1.0 + c as f64) * (3.0 * x[0]).sin() * (2.0 * x[1]).cos()).unwrap();
                let mut sweeps = None;
                for _ in 0..4 {
                    let info = ns.step(0.01).unwrap();
                    assert!(info.max_solve_residual.is_some());
                    sweeps = info.viscous_sweeps;
                }
                (ns, sweeps)
            };
            // νΔt/h² = 0.002 (the seed's S1 value) and 0.05.
            for nu in [0.002, 0.05] {
                let (t, st) = run(HelmholtzMethod::Transform, nu);
                let (r, sr) = run(HelmholtzMethod::Relaxation, nu);
                let (a, sa) = run(HelmholtzMethod::Auto, nu);
                assert_eq!(st, None);
                assert!(sr.is_some());
                if nu == 0.002 {
                    assert_eq!(sa, sr, "case {k}: auto takes relaxation at small νΔt/h²");
                } else {
                    assert_eq!(sa, None, "case {k}: auto takes the transform at νΔt/h² = 0.05");
                    assert_eq!(a.vel.u, t.vel.u);
                }
                for c in 0..D::N {
                    let scale = scan(&t.vel.u[c]).0;
                    let diff = t.vel.u[c].iter().zip(&r.vel.u[c]).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                    assert!(diff <= 1e-11 * scale, "case {k} nu {nu} component {c}: {diff:e} (scale {scale})");
                }
                let pscale = t.p.iter().map(|v| v.abs()).fold(0.0, f64::max);
                let pdiff = t.p.iter().zip(&r.p).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                assert!(pdiff <= 1e-9 * pscale, "case {k} nu {nu} pressure: {pdiff:e} (scale {pscale})");
            }
        }
    }

    #[test]
    fn relaxation_agrees_with_transform_2d() {
        relaxation_agrees::<D2>();
    }

    #[test]
    fn relaxation_agrees_with_transform_3d() {
        relaxation_agrees::<D3>();
    }

    /// Law: an inconsistent set-up is a typed error carrying the values, never a panic, and
    /// counts as a set-up error: an axis periodic on one face, an axis of one cell, and
    /// checkpoint arrays of the wrong length (each array named); a failed restore leaves the
    /// state unchanged.
    fn invalid_setup<D: Dim>() {
        let params = FluidParams { density: 1.0, viscosity: 0.05, body_force: [0.0; 3] };
        let grid = || MacGrid::<D>::new(&[6, 5, 4], 0.1, &[0.0; 3]);
        let mut one = Boundaries::closed();
        one.faces[1][0] = FaceBc::Periodic;
        match NavierStokes::new(grid(), one, params) {
            Err(e @ StepError::PeriodicOneFace { axis: 1 }) => assert!(e.is_setup()),
            other => panic!("expected PeriodicOneFace on axis 1, got {:?}", other.err()),
        }
        let thin = MacGrid::<D>::new(&[6, 1, 4], 0.1, &[0.0; 3]);
        match NavierStokes::new(thin, Boundaries::closed(), params) {
            Err(e @ StepError::TooFewCells { axis: 1, cells: 1 }) => assert!(e.is_setup()),
            other => panic!("expected TooFewCells on axis 1, got {:?}", other.err()),
        }
        let mut ns = NavierStokes::new(grid(), Boundaries::closed(), params).unwrap();
        let good = ns.save_state();
        let cells = good.p.len();
        let mut bad = good.clone();
        bad.p.pop();
        match ns.restore_state(bad) {
            Err(e @ StepError::CheckpointLength { what: FluidArray::Pressure, expected, got }) => {
                assert_eq!((expected, got), (cells, cells - 1));
                assert!(e.is_setup());
                assert_eq!(e.to_string(), format!("invalid fluid set-up: checkpoint pressure has {} values, the grid needs {cells}", cells - 1));
            }
            other => panic!("expected CheckpointLength for the pressure, got {other:?}"),
        }
        let mut bad = good.clone();
        bad.n_old[0].push(0.0);
        let n = good.n_old[0].len();
        assert!(matches!(
            ns.restore_state(bad),
            Err(StepError::CheckpointLength { what: FluidArray::AdvectionTerm(0), expected, got }) if expected == n && got == n + 1
        ));
        let mut bad = good.clone();
        bad.u[1].clear();
        bad.time = 3.0;
        assert!(matches!(ns.restore_state(bad), Err(StepError::CheckpointLength { what: FluidArray::Velocity(1), got: 0, .. })));
        assert_eq!(ns.time, good.time);
        ns.restore_state(good).unwrap();
    }

    #[test]
    fn invalid_setup_is_an_error_2d() {
        invalid_setup::<D2>();
    }

    #[test]
    fn invalid_setup_is_an_error_3d() {
        invalid_setup::<D3>();
    }
}
