//! Linear solvers for the constant-coefficient operators of the splitting.
//!
//! Every solve is of `(α I − β Δ_h) x = f` on a box of unknowns, with homogeneous boundary
//! conditions per axis side (the caller folds non-zero boundary values into `f`):
//!
//! * [`Location::Center`] unknowns sit at cell centres `0..m`; a Dirichlet side means the value
//!   on the face half a cell outside is 0 (ghost `x₋₁ = −x₀`), a Neumann side means a zero
//!   gradient there (ghost `x₋₁ = x₀`).
//! * [`Location::Node`] unknowns sit on grid nodes; a Dirichlet side means the boundary node is
//!   known (0) and is *not* among the unknowns; a Neumann side means the boundary node is an
//!   unknown with the mirror ghost `x₋₁ = x₁`.
//! * [`AxisBc::Periodic`] must be set on both sides.
//!
//! `Δ_h` is the standard (2·D+1)-point Laplacian with spacing `h`. The transform solver
//! diagonalises it by one real trigonometric transform per axis (see `transform.rs`); the
//! conjugate-gradient solver in `cg.rs` applies the same operator matrix-free and serves as
//! fallback and cross-check. For Helmholtz operators close to the identity (small `β/h²`, e.g.
//! the Crank–Nicolson step at small `νΔt/h²`) the relaxation solver in `relax.rs` does a few
//! Jacobi sweeps in one pass over memory and checks the residual of its result.

pub mod cg;
pub mod relax;
pub mod transform;

pub use cg::{CgParams, cg_solve};
pub use relax::RelaxSolver;
pub use transform::{SlabTransformSolver, TransformSolver};

use std::ops::Range;

/// Where the unknowns of an axis sit.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Location {
    /// Cell centres.
    Center,
    /// Grid nodes (cell faces along this axis).
    Node,
}

/// Homogeneous boundary condition on one side of an axis.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum AxisBc {
    /// Zero value.
    Dirichlet,
    /// Zero normal gradient.
    Neumann,
    /// Periodic (both sides).
    Periodic,
}

/// Discretisation of one axis for a solve.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct AxisSpec {
    /// Unknowns at centres or nodes.
    pub location: Location,
    /// Low side.
    pub lo: AxisBc,
    /// High side.
    pub hi: AxisBc,
}

/// Where the unknowns are inside the caller's array.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveLayout {
    /// Extents of the whole array (x fastest).
    pub dims: [usize; 3],
    /// The block of unknowns along each axis; entries outside it are neither read nor written.
    pub sub: [Range<usize>; 3],
    /// Number of active axes (2 or 3); axes beyond it have extent 1 and no coupling.
    pub ndim: usize,
    /// Grid spacing.
    pub h: f64,
    /// Per active axis: location and boundary conditions.
    pub axes: [AxisSpec; 3],
}

/// How the Helmholtz solves `(I − βΔ_h)x = f` of the viscous step are done.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum HelmholtzMethod {
    /// Relaxation when it needs at most [`AUTO_MAX_SWEEPS`] sweeps for its tolerance, else
    /// the transform solve.
    #[default]
    Auto,
    /// Always the direct transform solve.
    Transform,
    /// Always relaxation (an error if it would need more than [`relax::MAX_SWEEPS`]).
    Relaxation,
}

/// `Auto` picks relaxation up to this many sweeps, and only while its per-thread pipeline
/// ([`RelaxSolver::pipeline_bytes`]) is at most [`AUTO_MAX_PIPELINE_BYTES`]. Measured on the
/// 2-vCPU machine (1 MB L2 per core; docs/speed.md), viscous stage of 3 solves, 2 threads, load
/// ≈ 8: 3D 10 × 297 × 650, 8 sweeps (1.06 MB) 0.15 s against 0.37 s by transform, 12 sweeps
/// (1.5 MB, out of L2) 0.82 s against 0.35 s; 2D 1536 × 2304, 8 sweeps 0.12 s against
/// 0.33–0.45 s.
pub const AUTO_MAX_SWEEPS: usize = 8;

/// See [`AUTO_MAX_SWEEPS`].
pub const AUTO_MAX_PIPELINE_BYTES: usize = 1 << 20 | 1 << 18;

/// Default relative-residual tolerance of the relaxation solves.
pub const RELAX_TOL: f64 = 1e-13;

/// What a solve did.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct SolveInfo {
    /// Iterations (1 for a direct solve).
    pub iterations: usize,
    /// Relative residual ‖(αI − βΔ)x − f‖/‖f‖, when it was computed.
    pub residual: Option<f64>,
}

/// A failed solve.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// The layout's dimension is neither 2 nor 3.
    #[error("invalid solver layout: ndim must be 2 or 3, got {ndim}")]
    Dimension {
        /// The layout's `ndim`.
        ndim: usize,
    },
    /// The grid spacing is not finite and positive.
    #[error("invalid solver layout: grid spacing must be finite and positive, got {h}")]
    Spacing {
        /// The layout's `h`.
        h: f64,
    },
    /// A sub range is empty or reaches beyond the array extent.
    #[error("invalid solver layout: axis {axis}: sub range {start}..{end} must be non-empty and inside 0..{extent}")]
    SubRange {
        /// Axis (0 = x).
        axis: usize,
        /// Start of the sub range.
        start: usize,
        /// End of the sub range (exclusive).
        end: usize,
        /// Array extent `dims[axis]`.
        extent: usize,
    },
    /// An axis beyond `ndim` has an extent other than 1.
    #[error(
        "invalid solver layout: axis {axis} is beyond ndim = {ndim} and must have extent 1, got dims {extent} sub {start}..{end}"
    )]
    ExtentBeyondDimension {
        /// Axis (0 = x).
        axis: usize,
        /// The layout's `ndim`.
        ndim: usize,
        /// Array extent `dims[axis]`.
        extent: usize,
        /// Start of the sub range.
        start: usize,
        /// End of the sub range (exclusive).
        end: usize,
    },
    /// Periodic on one side of an axis only.
    #[error("invalid solver layout: axis {axis}: periodic must be set on both sides, got {lo:?}/{hi:?}")]
    PeriodicOneSide {
        /// Axis (0 = x).
        axis: usize,
        /// Condition on the low side.
        lo: AxisBc,
        /// Condition on the high side.
        hi: AxisBc,
    },
    /// A Node Neumann/Neumann axis with fewer than two unknowns.
    #[error("invalid solver layout: axis {axis}: Node Neumann/Neumann needs at least 2 unknowns, got {unknowns}")]
    TooFewUnknowns {
        /// Axis (0 = x).
        axis: usize,
        /// Unknowns along it (the sub range length).
        unknowns: usize,
    },
    /// An array's length does not match the layout's extents.
    #[error("invalid solver layout: {what} has {got} entries, layout dims {dims:?} need {expected}")]
    LengthMismatch {
        /// Which array (`data`, `x`, `out`).
        what: &'static str,
        /// The product of `dims`.
        expected: usize,
        /// Its length.
        got: usize,
        /// The layout's extents.
        dims: [usize; 3],
    },
    /// The coefficients of `αI − βΔ_h` are outside what the method accepts.
    #[error("invalid solve coefficients: {method} needs {needs}; got alpha = {alpha}, beta = {beta}")]
    Coefficients {
        /// The method (`CG`, `relaxation`, `the transform solver`).
        method: &'static str,
        /// What it needs, e.g. `finite alpha > 0, beta >= 0`.
        needs: &'static str,
        /// The α passed.
        alpha: f64,
        /// The β passed.
        beta: f64,
    },
    /// The residual exceeds the tolerance.
    #[error("linear solve missed its tolerance: residual {residual:.3e} > {tol:.1e} after {iterations} iterations")]
    Tolerance {
        /// Reached relative residual.
        residual: f64,
        /// Required one.
        tol: f64,
        /// Iterations spent.
        iterations: usize,
    },
    /// A non-finite value appeared.
    #[error("non-finite value in linear solve")]
    NonFinite,
    /// More ranks than unknowns along an axis the slab solver splits among them.
    #[error("{ranks} ranks, but axis {axis} of this solve has only {unknowns} unknowns to split among them; run on at most {unknowns} ranks")]
    TooManyRanks {
        /// Axis (0 = x).
        axis: usize,
        /// Unknowns along it.
        unknowns: usize,
        /// Ranks of the communicator.
        ranks: usize,
    },
    /// The method cannot solve this operator (e.g. relaxation that would not converge).
    #[error("{0}")]
    Unsuitable(String),
}
