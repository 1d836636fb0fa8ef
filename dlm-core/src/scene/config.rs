//! What serde reads from a scene file (`*Config`); see `params.rs` for the validated form.

use serde::{Deserialize, Serialize};

/// A whole scene.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Free text shown by `dlm check`.
    #[serde(default)]
    pub title: Option<String>,
    /// The box and its cells.
    pub grid: GridConfig,
    /// Fluid constants.
    pub fluid: FluidConfig,
    /// Face conditions (default: closed box).
    #[serde(default)]
    pub boundaries: Option<BoundariesConfig>,
    /// Time stepping.
    pub time: TimeConfig,
    /// Initial velocity (default: rest).
    #[serde(default)]
    pub initial: Option<InitialConfig>,
    /// Linear-solver options.
    #[serde(default)]
    pub solver: Option<SolverConfig>,
    /// Output options (default: summary and history only).
    #[serde(default)]
    pub output: Option<OutputConfig>,
    /// Checkpoints (default: none).
    #[serde(default)]
    pub checkpoint: Option<CheckpointConfig>,
    /// Rigid particles (default: none, a fluid-only run).
    #[serde(default)]
    pub particles: Option<crate::particles::ParticlesConfig>,
    /// Contact model between particles and with the walls (default: none).
    #[serde(default)]
    pub collisions: Option<dem_collisions::CollisionsConfig>,
    /// DEM sub-stepping of the particle update while contacts are active (default: none —
    /// contact forces are evaluated once per fluid step, which suits soft short-range models).
    #[serde(default)]
    pub dem: Option<dem_collisions::SubStepConfig>,
    /// Lubrication correction of the film below the resolved gap (default: none; see
    /// `particles::lubrication`). Needs `[collisions]`; not with `[dem]`.
    #[serde(default)]
    pub lubrication: Option<crate::particles::LubricationConfig>,
}

/// When to write checkpoints (`dlm run --resume` continues from the newest complete one).
#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CheckpointConfig {
    /// Every N steps.
    #[serde(default)]
    pub every_steps: Option<u64>,
    /// Every T seconds of wall-clock time.
    #[serde(default)]
    pub every_seconds: Option<f64>,
    /// Keep, beyond the newest two, the checkpoints whose step is a multiple of N.
    #[serde(default)]
    pub keep_every_steps: Option<u64>,
}

/// The fictitious domain: an axis-aligned box meshed by equal cubic cells.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GridConfig {
    /// Extents per axis (2 or 3 numbers; their count is the dimension).
    #[serde(rename = "box")]
    pub extent: Vec<f64>,
    /// Lower corner (default 0).
    #[serde(default)]
    pub origin: Option<Vec<f64>>,
    /// Cells per axis; `h` must then be absent (it is box / cells and must agree per axis).
    #[serde(default)]
    pub cells: Option<Vec<usize>>,
    /// Cell size; `cells` must then be absent (cells = round(box / h), which must fit).
    #[serde(default)]
    pub h: Option<f64>,
}

/// The fluid.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FluidConfig {
    /// Density ρf.
    pub density: f64,
    /// Kinematic viscosity ν.
    pub viscosity: f64,
    /// Body force per unit mass on the whole box (e.g. a driving pressure gradient).
    #[serde(default)]
    pub body_force: Option<Vec<f64>>,
    /// Gravity (acts on the particles' excess mass; default 0).
    #[serde(default)]
    pub gravity: Option<Vec<f64>>,
}

/// Face conditions: `default` for every face not named, then `x-lo`, `x-hi`, `y-lo`, …
#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct BoundariesConfig {
    /// Every face not named (default: a motionless wall).
    #[serde(default)]
    pub default: Option<FaceConfig>,
    /// x = origin.
    #[serde(default)]
    pub x_lo: Option<FaceConfig>,
    /// x = origin + box.
    #[serde(default)]
    pub x_hi: Option<FaceConfig>,
    /// y = origin.
    #[serde(default)]
    pub y_lo: Option<FaceConfig>,
    /// y = origin + box.
    #[serde(default)]
    pub y_hi: Option<FaceConfig>,
    /// z = origin.
    #[serde(default)]
    pub z_lo: Option<FaceConfig>,
    /// z = origin + box.
    #[serde(default)]
    pub z_hi: Option<FaceConfig>,
}

/// One face.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FaceConfig {
    /// No-slip wall, optionally sliding tangentially (a lid).
    Wall {
        /// Wall velocity (tangential components used).
        #[serde(default)]
        velocity: Option<Vec<f64>>,
    },
    /// Prescribed velocity.
    Inflow {
        /// The velocity vector (its normal component is the inflow).
        velocity: Vec<f64>,
        /// `uniform` (default) or `parabolic` (mean equal to `velocity`).
        #[serde(default)]
        profile: Option<crate::grid::InflowProfile>,
        /// Ramp time τ of 1 − e^{−t/τ}.
        #[serde(default)]
        ramp: Option<f64>,
    },
    /// Zero normal gradient, p = 0.
    Outflow {},
    /// Periodic (both faces of the axis).
    Periodic {},
}

/// Time stepping: either a fixed `dt`, or a CFL number with `dt_max`; and either `until` or
/// `steps`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TimeConfig {
    /// Fixed time step.
    #[serde(default)]
    pub dt: Option<f64>,
    /// Target Courant number for an adaptive step (default 0.5).
    #[serde(default)]
    pub cfl: Option<f64>,
    /// Upper bound of the adaptive step.
    #[serde(default)]
    pub dt_max: Option<f64>,
    /// End time.
    #[serde(default)]
    pub until: Option<f64>,
    /// Number of steps.
    #[serde(default)]
    pub steps: Option<u64>,
    /// Largest Courant number accepted before a step is reported as unstable (default 1).
    #[serde(default)]
    pub cfl_limit: Option<f64>,
    /// When a guard trips (CFL above its limit, a non-finite value, a solve missing its
    /// tolerance, an excessive overlap, a particle leaving the box), go back to the start of the
    /// step and retry it with the step cut by `retry_factor`, up to this many times per step
    /// (default 0: stop). The step then grows back by 1/√factor per good step.
    #[serde(default)]
    pub retries: Option<u32>,
    /// Factor of each cut (default 0.5).
    #[serde(default)]
    pub retry_factor: Option<f64>,
    /// Stop early at steady state: when, over 10 consecutive steps, the box-mean fluid velocity
    /// and every particle's velocity, angular velocity, force and torque change by less than
    /// `steady` × Δt relative to their size (a relative rate per unit time). `until`/`steps`
    /// stay the upper bound.
    #[serde(default)]
    pub steady: Option<f64>,
}

/// Initial velocity fields.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum InitialConfig {
    /// u = 0.
    Rest {},
    /// Taylor–Green vortex in the x–y plane: u = A sin(kx) cos(ky), v = −A cos(kx) sin(ky).
    TaylorGreen {
        /// Amplitude A.
        amplitude: f64,
        /// Wavenumber k (default 2π / box x).
        #[serde(default)]
        wavenumber: Option<f64>,
    },
    /// Gaussian (Lamb–Oseen-like) vortex in the x–y plane, projected to be divergence-free.
    Vortex {
        /// Centre (x, y).
        center: Vec<f64>,
        /// Core radius.
        radius: f64,
        /// Peak swirl speed.
        speed: f64,
    },
}

/// Linear-solver options.
#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SolverConfig {
    /// Check every solve's residual (default true; costs one operator application per solve).
    #[serde(default)]
    pub verify: Option<bool>,
    /// Viscous Helmholtz solves: `auto` (default: relaxation when it needs few sweeps, else
    /// the transform solve), `transform` or `relaxation`.
    #[serde(default)]
    pub viscous: Option<ViscousSolverConfig>,
    /// Relative-residual tolerance of relaxation solves (default 1e-13).
    #[serde(default)]
    pub tolerance: Option<f64>,
}

/// `[solver] viscous`.
#[derive(Copy, Clone, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ViscousSolverConfig {
    /// Relaxation when cheap, else transform.
    Auto,
    /// Always the transform solve.
    Transform,
    /// Always relaxation.
    Relaxation,
}

/// Outputs.
#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Simulated time between history rows (default: every step).
    #[serde(default)]
    pub interval: Option<f64>,
    /// A history row every N steps instead (not with `interval`).
    #[serde(default)]
    pub every_steps: Option<u64>,
    /// Simulated time between ParaView frames (default: no frames).
    #[serde(default)]
    pub frames: Option<f64>,
    /// ParaView frames at these simulated times (ascending), besides any `frames` interval.
    #[serde(default)]
    pub frame_times: Option<Vec<f64>>,
    /// Frame format: `vti` (default; image data, ParaView) or `vtu` (unstructured; meshio too).
    #[serde(default)]
    pub format: Option<FrameFormat>,
    /// Also write each frame as an OpenFOAM case in `out/foam` (U, p, alpha.solid and the
    /// particles as a lagrangian cloud): `foam = { coarsen = 1 }`.
    #[serde(default)]
    pub foam: Option<FoamOutputConfig>,
}

/// OpenFOAM output of the frames.
#[derive(Clone, Debug, Deserialize, Serialize, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FoamOutputConfig {
    /// Grid cells per OpenFOAM cell along each axis (default 1); must divide the cell counts.
    #[serde(default)]
    pub coarsen: Option<usize>,
}

/// File format of the field frames.
#[derive(Copy, Clone, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FrameFormat {
    /// VTK XML image data (`.vti`), raw-appended binary.
    #[default]
    Vti,
    /// VTK XML unstructured grid (`.vtu`), which meshio also reads.
    Vtu,
}
