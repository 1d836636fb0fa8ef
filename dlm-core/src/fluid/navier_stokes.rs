//! The fluid time step (see the module doc of `fluid` for the equations).

use super::bc::{BcEval, Ghost, for_each_on_plane};
use super::ops::{
    RhsCoefficients, divergence_and_scaled, divergence_on_planes, divergence_to_center, explicit_rhs, for_unknown_faces,
    gradient_at_face, project_component, unknown_range,
};
use crate::parallel::Comm;
use crate::parallel::halo::{HaloPlan, PlaneSplit, chained_sums};
use std::borrow::Cow;
use std::ops::Range;
use std::sync::Arc;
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
    /// The stencil work split into slabs of planes among the ranks ([`Self::distribute`]);
    /// `None` on one rank and when every rank steps the whole box.
    split: Option<Split>,
}

/// The stencil work of a [`NavierStokes`] split among ranks along the slowest axis (y in 2D,
/// z in 3D), `crate::parallel::halo`: each rank computes its own planes of every array, which
/// are the planes of its slab in the transform solves, and reads its neighbours' planes
/// next to them from halo exchanges.
struct Split {
    comm: Arc<dyn Comm>,
    /// Who owns which planes: the face arrays of each component (index c), then the cells
    /// (index `D::N`).
    splits: Vec<PlaneSplit>,
    /// The velocity components and the pressure, one plane beyond the footprint.
    state: HaloPlan,
    /// The velocity components (u* before the divergence).
    faces: HaloPlan,
    /// The cell array φ (before the velocity update).
    cells: HaloPlan,
    buf: Vec<f64>,
}

impl Split {
    fn own(&self, i: usize) -> Range<usize> {
        self.splits[i].own[self.comm.rank()].clone()
    }

    fn values(&self, i: usize) -> Range<usize> {
        self.splits[i].values(self.comm.rank())
    }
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
            split: None,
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
        let cells = self.own(D::N);
        divergence_on_planes(&self.grid, &self.vel.u, &mut self.div, cells);
        // −Δφ = −∇·u (β = 1 keeps the operator positive semi-definite).
        self.phi.iter_mut().zip(&self.div).for_each(|(p, d)| *p = -d);
        self.solve_poisson()
            .map_err(|e| StepError::Solve { stage: "projection", step: self.step_count, time: self.time, source: e })?;
        if let Some(sp) = &self.split {
            sp.cells.exchange(&*sp.comm, &mut [&mut self.phi[..]]);
        }
        let slow = D::N - 1;
        for c in 0..D::N {
            let (bc, phi, own) = (&self.bc, &self.phi, self.own(c));
            for_unknown_faces(bc, c, &mut self.vel.u[c], |idx, v| {
                if own.contains(&idx[slow]) {
                    *v -= gradient_at_face(bc, phi, c, idx)
                }
            });
        }
        self.bc.apply_boundary_nodes(&mut self.vel.u, self.time);
        self.exchange_state();
        self.velocity_changed();
        Ok(())
    }

    /// This rank's planes (of the slowest axis) of array `i`: the face array of component `i`,
    /// or the cells for `i = D::N`; all planes on one rank.
    fn own(&self, i: usize) -> Range<usize> {
        match &self.split {
            Some(sp) => sp.own(i),
            None => 0..if i < D::N { self.grid.face_dims(i)[D::N - 1] } else { self.grid.n[D::N - 1] },
        }
    }

    /// The halo planes of the velocity and pressure from the neighbour ranks (split stencils).
    fn exchange_state(&mut self) {
        if let Some(sp) = &self.split {
            let [u0, u1, u2] = &mut self.vel.u;
            let mut arrays: Vec<&mut [f64]> = vec![&mut u0[..], &mut u1[..], &mut u2[..]];
            arrays.truncate(D::N);
            arrays.push(&mut self.p[..]);
            sp.state.exchange(&*sp.comm, &mut arrays);
        }
    }

    /// Whether `v` holds on some rank (`v` itself on one rank). Collective with split stencils.
    pub fn any_rank(&self, v: bool) -> bool {
        match &self.split {
            Some(sp) => !sp.comm.all_and(!v),
            None => v,
        }
    }

    /// Whether the stencil work is split among ranks (each rank holds valid values only on its
    /// planes and their halos; [`Self::whole_fields`] and [`Self::gathered_state`] give whole
    /// arrays).
    pub fn is_split(&self) -> bool {
        self.split.is_some()
    }

    /// The velocity and pressure as whole arrays: borrowed, or with split stencils gathered from
    /// every rank (collective: every rank calls it at the same point).
    pub fn whole_fields(&self) -> (Cow<'_, [Vec<f64>; 3]>, Cow<'_, [f64]>) {
        let Some(sp) = &self.split else { return (Cow::Borrowed(&self.vel.u), Cow::Borrowed(&self.p[..])) };
        let mut u = self.vel.u.clone();
        let mut p = self.p.clone();
        let mut buf = Vec::new();
        for c in 0..D::N {
            sp.splits[c].gather(&*sp.comm, &mut u[c], &mut buf);
        }
        sp.splits[D::N].gather(&*sp.comm, &mut p, &mut buf);
        (Cow::Owned(u), Cow::Owned(p))
    }

    /// [`Self::save_state`] with whole arrays (gathered from every rank with split stencils;
    /// collective): what a checkpoint holds.
    pub fn gathered_state(&self) -> FluidState {
        let mut s = self.save_state();
        if let Some(sp) = &self.split {
            let mut buf = Vec::new();
            for c in 0..D::N {
                sp.splits[c].gather(&*sp.comm, &mut s.u[c], &mut buf);
                sp.splits[c].gather(&*sp.comm, &mut s.n_old[c], &mut buf);
            }
            sp.splits[D::N].gather(&*sp.comm, &mut s.p, &mut buf);
        }
        s
    }

    /// Per velocity component, `Σ_q f(c, q, u_c[q])` over the whole array in index order (a
    /// left-to-right sum from 0, as one rank adds; with split stencils the ranks add their
    /// planes in turn, [`chained_sums`], so the sums are bitwise one rank's).
    pub fn ordered_sums(&self, f: impl Fn(usize, usize, f64) -> f64) -> [f64; 3] {
        let add = |acc: &mut [f64], ranges: &dyn Fn(usize) -> Range<usize>| {
            for c in 0..D::N {
                let r = ranges(c);
                let mut s = acc[c];
                for (q, v) in self.vel.u[c][r.clone()].iter().enumerate() {
                    s += f(c, r.start + q, *v);
                }
                acc[c] = s;
            }
        };
        let mut acc = [0.0; 3];
        match &self.split {
            Some(sp) => chained_sums(&*sp.comm, &mut acc[..D::N], |a| add(a, &|c| sp.values(c))),
            None => add(&mut acc, &|c| 0..self.vel.u[c].len()),
        }
        acc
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
        let Some(sp) = &self.split else {
            divergence_to_center(&self.grid, &self.vel.u, &mut self.div);
            return self.div.par_iter().map(|v| v.abs()).reduce(|| 0.0, f64::max);
        };
        divergence_on_planes(&self.grid, &self.vel.u, &mut self.div, sp.own(D::N));
        let mut m = [self.div[sp.values(D::N)].par_iter().map(|v| v.abs()).reduce(|| 0.0, f64::max)];
        sp.comm.all_max(&mut m);
        m[0]
    }

    /// Largest Courant number Δt Σₐ max|u_a| / h for a step `dt` (uses the maxima found by
    /// the end-of-step scan; recomputed when the velocity was set from outside).
    pub fn cfl(&self, dt: f64) -> f64 {
        let mut m = self.max_abs;
        if let Some(sp) = &self.split
            && m[..D::N].iter().any(|v| v.is_nan())
        {
            for a in 0..D::N {
                m[a] = scan(&self.vel.u[a][sp.values(a)]).0;
            }
            sp.comm.all_max(&mut m[..D::N]);
        }
        (0..D::N)
            .map(|a| if m[a].is_nan() { scan(&self.vel.u[a]).0 } else { m[a] })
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
        let poisson = SlabTransformSolver::new(self.poisson.layout().clone(), comm.clone()).map_err(setup)?;
        // The stencils are split too when every solve's slabs are planes of the slowest axis
        // and that axis is not periodic (its wrap-around halos are not done); otherwise every
        // rank steps the whole box.
        let slow = D::N - 1;
        let size = comm.size();
        let same_axis = helmholtz.iter().chain([&poisson]).all(|s| s.slab_axis() == slow);
        let mut splits = Vec::new();
        if same_axis && !self.bc.bcs.is_periodic(slow) && size > 1 {
            for c in 0..=D::N {
                let dims = if c < D::N { self.grid.face_dims(c) } else { self.grid.n };
                let sub = if c < D::N { unknown_range(&self.bc, c, slow) } else { 0..self.grid.n[slow] };
                let plane_len: usize = dims[..slow].iter().product();
                match PlaneSplit::new(plane_len, dims[slow], sub, size) {
                    Some(s) => splits.push(s),
                    None => break,
                }
            }
        }
        self.split = (splits.len() == D::N + 1).then(|| {
            let faces: Vec<usize> = (0..D::N).collect();
            let all: Vec<usize> = (0..=D::N).collect();
            Split {
                state: HaloPlan::subset(&splits, &all, 1),
                faces: HaloPlan::subset(&splits, &faces, 1),
                cells: HaloPlan::subset(&splits, &[D::N], 1),
                splits,
                comm,
                buf: Vec::new(),
            }
        });
        self.slabs = Some(SlabSolves { helmholtz, poisson });
        Ok(())
    }

    /// Per step, with split stencils: the values this rank sends to its neighbours in halo
    /// exchanges and the messages (sent + received), not counting the relaxation solves'
    /// halos; `None` without.
    pub fn halo_traffic(&self) -> Option<(usize, usize)> {
        let sp = self.split.as_ref()?;
        let me = sp.comm.rank();
        let (mut values, mut msgs) = (0, 0);
        for plan in [&sp.state, &sp.faces, &sp.cells] {
            let (out, _, m) = plan.traffic(me);
            values += out;
            msgs += m;
        }
        Some((values, msgs))
    }

    /// `−Δφ = rhs` in `phi`, on one rank or split among several.
    fn solve_poisson(&mut self) -> Result<SolveInfo, SolveError> {
        match (&mut self.slabs, &mut self.split) {
            // Verified: the residual needs the whole right-hand side and solution.
            (Some(s), Some(sp)) if self.verify_solves => {
                sp.splits[D::N].gather(&*sp.comm, &mut self.phi, &mut sp.buf);
                s.poisson.solve(&mut self.phi, 0.0, 1.0, true)
            }
            (Some(s), Some(_)) => s.poisson.solve_slab(&mut self.phi, 0.0, 1.0),
            (Some(s), None) => s.poisson.solve(&mut self.phi, 0.0, 1.0, self.verify_solves),
            (None, _) => self.poisson.solve(&mut self.phi, 0.0, 1.0, self.verify_solves),
        }
    }

    /// The viscous solve of component `c`: by `sweeps` relaxation sweeps, or by the transform.
    fn solve_viscous(&mut self, c: usize, beta: f64, sweeps: Option<usize>) -> Result<SolveInfo, SolveError> {
        let data = &mut self.ustar[c];
        match (sweeps, &mut self.slabs, &mut self.split) {
            (Some(k), _, Some(sp)) => {
                // f on sweeps + 1 planes beyond this rank's, its planes solved, and the per-plane
                // residual sums of every rank added in plane order (as on one rank).
                let plan = HaloPlan::subset(&sp.splits, &[c], k + 1);
                plan.exchange(&*sp.comm, &mut [&mut data[..]]);
                let sub = unknown_range(&self.bc, c, D::N - 1);
                let own = sp.own(c);
                let planes = own.start.max(sub.start) - sub.start..own.end.min(sub.end) - sub.start;
                let sums = self.relax[c].solve_planes(data, 1.0, beta, k, planes.clone())?;
                let size = sp.comm.size();
                let counts: Vec<usize> = (0..size)
                    .map(|r| {
                        let o = &sp.splits[c].own[r];
                        2 * (o.end.min(sub.end) - o.start.max(sub.start))
                    })
                    .collect();
                let mine: Vec<f64> = sums.iter().flat_map(|&(a, b)| [a, b]).collect();
                let mut all = vec![0.0; counts.iter().sum()];
                sp.comm.all_gather(&mine, &mut all, &counts);
                let pairs: Vec<(f64, f64)> = all.chunks_exact(2).map(|p| (p[0], p[1])).collect();
                RelaxSolver::conclude(&pairs, k, self.relax_tol)
            }
            (Some(k), _, None) => self.relax[c].solve(data, 1.0, beta, k, self.relax_tol),
            (None, Some(s), Some(sp)) if self.verify_solves => {
                sp.splits[c].gather(&*sp.comm, data, &mut sp.buf);
                s.helmholtz[c].solve(data, 1.0, beta, true)
            }
            (None, Some(s), Some(_)) => s.helmholtz[c].solve_slab(data, 1.0, beta),
            (None, Some(s), None) => s.helmholtz[c].solve(data, 1.0, beta, self.verify_solves),
            (None, None, _) => self.helmholtz[c].solve(data, 1.0, beta, self.verify_solves),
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
            let own = self.own(c);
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
                own,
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
            let (step, t0) = (self.step_count, t0);
            let err = |e| StepError::Solve { stage: "viscous", step, time: t0, source: e };
            let sweeps = self.viscous_sweeps(c, beta).map_err(err)?;
            if let Some(k) = sweeps {
                info.viscous_sweeps = Some(info.viscous_sweeps.map_or(k, |m: usize| m.max(k)));
            }
            let res = self.solve_viscous(c, beta, sweeps).map_err(err)?;
            note(res.residual);
        }
        // The solves leave the prescribed nodes as set above; only the periodic copies change.
        self.bc.copy_periodic_nodes(&mut self.ustar);
        info.viscous_seconds = clock.elapsed().as_secs_f64();

        // 3. projection
        let clock = std::time::Instant::now();
        if let Some(sp) = &self.split {
            let [u0, u1, u2] = &mut self.ustar;
            let mut arrays: Vec<&mut [f64]> = vec![&mut u0[..], &mut u1[..], &mut u2[..]];
            arrays.truncate(D::N);
            sp.faces.exchange(&*sp.comm, &mut arrays);
        }
        // −Δφ = −∇·u*/Δt (β = 1 keeps the operator positive semi-definite), in the pass that
        // computes ∇·u*.
        let cells = self.own(D::N);
        divergence_and_scaled(
            &self.grid,
            &self.ustar,
            &mut self.div,
            &mut self.phi,
            -(1.0 / dt),
            cells,
        );
        let res = self
            .solve_poisson()
            .map_err(|e| StepError::Solve { stage: "projection", step: self.step_count, time: t0, source: e })?;
        note(res.residual);
        if let Some(sp) = &self.split {
            sp.cells.exchange(&*sp.comm, &mut [&mut self.phi[..]]);
        }
        // The end-of-step scan (max |u_a| for the CFL number, non-finite values) is fused
        // into the velocity update; the prescribed entries are scanned after they are set.
        let mut scans = [(0.0, true); 3];
        for c in 0..D::N {
            let own = self.own(c);
            scans[c] = project_component(
                &self.bc,
                &self.ustar[c],
                &self.phi,
                c,
                dt,
                &mut self.vel.u[c],
                own,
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
        let cells = match &self.split {
            Some(sp) => sp.values(D::N),
            None => 0..self.p.len(),
        };
        self.p[cells.clone()]
            .par_iter_mut()
            .zip(self.phi[cells.clone()].par_iter().zip(self.div[cells].par_iter()))
            .for_each(|(p, (f, d))| *p += f - half_nu * d);
        self.exchange_state();
        if let Some(sp) = &self.split {
            // max |u_c| over every rank (order-free) and whether any rank saw a non-finite value.
            let mut m = [0.0; 6];
            for c in 0..D::N {
                m[c] = scans[c].0;
                m[3 + c] = if scans[c].1 { 0.0 } else { 1.0 };
            }
            sp.comm.all_max(&mut m);
            for c in 0..D::N {
                scans[c] = (m[c], m[3 + c] == 0.0);
            }
        }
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
                let q = match &self.split {
                    // The first non-finite value of the whole array: the lowest over the ranks.
                    Some(sp) => {
                        let r = sp.values(c);
                        let mine = self.vel.u[c][r.clone()].iter().position(|v| !v.is_finite()).map_or(f64::NEG_INFINITY, |q| -((r.start + q) as f64));
                        let mut m = [mine];
                        sp.comm.all_max(&mut m);
                        // None on any rank's planes: a prescribed node, the same on every rank.
                        if m[0].is_finite() { (-m[0]) as usize } else { self.vel.u[c].iter().position(|v| !v.is_finite()).unwrap_or(0) }
                    }
                    None => self.vel.u[c].iter().position(|v| !v.is_finite()).expect("scan found one"),
                };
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

    /// Law: with the stencils split among 2, 3 and 4 thread-ranks (halo exchange, slab solves
    /// without the gather), the whole fields gathered after each step, the pressure, the
    /// velocity maxima, the max divergence, the per-component sums and a checkpoint's arrays
    /// are bitwise those of one rank: a lid-driven box and an inflow/outflow column (upwinded
    /// outflow layers), with transform viscous solves (verified and not) and relaxation
    /// sweeps; 2D and 3D. A slab axis that is periodic leaves every rank stepping the box.
    fn split_matches_serial<D: Dim>() {
        use crate::parallel::ThreadComm;
        let last = D::N - 1;
        let mut lid = Boundaries::closed();
        lid.faces[last][1] = FaceBc::Wall { velocity: [1.0, 0.5, 0.0] };
        let mut column = Boundaries::closed();
        let mut v = [0.0; 3];
        v[last] = 2.0;
        column.faces[last] = [FaceBc::Inflow { velocity: v, profile: InflowProfile::Parabolic, ramp: Some(0.02) }, FaceBc::Outflow];
        let cells = [9, 8, 11];
        for (k, bcs) in [lid, column].into_iter().enumerate() {
            for (method, verify, nu) in [(HelmholtzMethod::Transform, false, 0.05), (HelmholtzMethod::Transform, true, 0.05), (HelmholtzMethod::Relaxation, false, 0.002)] {
                let build = || {
                    let grid = MacGrid::<D>::new(&cells, 0.1, &[0.0; 3]);
                    let params = FluidParams { density: 1.0, viscosity: nu, body_force: [0.3, 0.0, 0.0] };
                    let mut ns = NavierStokes::new(grid, bcs.clone(), params).unwrap();
                    ns.viscous_method = method;
                    ns.verify_solves = verify;
                    ns
                };
                let run = |ns: &mut NavierStokes<D>| {
                    ns.set_velocity(|c, x| (1.0 + c as f64) * (3.0 * x[0]).sin() * (2.0 * x[1]).cos() * (1.0 + x[2])).unwrap();
                    ns.project_velocity().unwrap();
                    let mut out = Vec::new();
                    for _ in 0..4 {
                        let cfl = ns.cfl(0.01);
                        let info = ns.step(0.01).unwrap();
                        let div = ns.max_divergence();
                        let sums = ns.ordered_sums(|c, q, v| v * v + (c + q) as f64 * 1e-3 * v);
                        let (u, p) = ns.whole_fields();
                        out.push((cfl, info.max_solve_residual, div, sums, u.into_owned(), p.into_owned()));
                    }
                    (out, ns.gathered_state())
                };
                let serial = run(&mut build());
                for ranks in 2..=4 {
                    let got: Vec<_> = std::thread::scope(|s| {
                        let hs: Vec<_> = ThreadComm::group(ranks)
                            .into_iter()
                            .map(|c| {
                                let (build, run) = (&build, &run);
                                s.spawn(move || {
                                    let mut ns = build();
                                    ns.distribute(Arc::new(c)).unwrap();
                                    assert!(ns.is_split());
                                    run(&mut ns)
                                })
                            })
                            .collect();
                        hs.into_iter().map(|h| h.join().unwrap()).collect()
                    });
                    for (r, (steps, state)) in got.iter().enumerate() {
                        let what = format!("{}D case {k} {method:?} verify {verify}: {ranks} ranks, rank {r}", D::N);
                        for (n, (a, b)) in steps.iter().zip(&serial.0).enumerate() {
                            assert_eq!(a.0.to_bits(), b.0.to_bits(), "{what} step {n}: cfl");
                            assert_eq!(a.1.map(f64::to_bits), b.1.map(f64::to_bits), "{what} step {n}: residual");
                            assert_eq!(a.2.to_bits(), b.2.to_bits(), "{what} step {n}: divergence");
                            assert_eq!(a.3.map(f64::to_bits), b.3.map(f64::to_bits), "{what} step {n}: sums");
                            for c in 0..D::N {
                                let d = a.4[c].iter().zip(&b.4[c]).position(|(x, y)| x.to_bits() != y.to_bits());
                                assert_eq!(d, None, "{what} step {n}: velocity {c}");
                            }
                            assert!(a.5.iter().zip(&b.5).all(|(x, y)| x.to_bits() == y.to_bits()), "{what} step {n}: pressure");
                        }
                        assert_eq!(state, &serial.1, "{what}: gathered state");
                    }
                }
            }
        }
        // A periodic slab axis: the solves are split, the stencils are not.
        let mut per = Boundaries::closed();
        per.faces[last] = [FaceBc::Periodic, FaceBc::Periodic];
        let mut ns = NavierStokes::new(MacGrid::<D>::new(&cells, 0.1, &[0.0; 3]), per, FluidParams { density: 1.0, viscosity: 0.05, body_force: [0.0; 3] }).unwrap();
        ns.distribute(Arc::new(ThreadComm::group(2).remove(0))).unwrap();
        assert!(!ns.is_split());
    }

    #[test]
    fn split_stencils_match_serial_2d() {
        split_matches_serial::<D2>();
    }

    #[test]
    fn split_stencils_match_serial_3d() {
        split_matches_serial::<D3>();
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
