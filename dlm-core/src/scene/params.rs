//! Validated scene numbers (`*Params`).

use super::config::*;
use super::SceneError;
use crate::fluid::FluidParams;
use crate::grid::MacGrid;
use crate::particles::{Lubrication, ParticlesContext, ParticlesParams};
use dem_collisions::{ContactModel, D2, D3, SubStepCoupling, SubStepParams};
use crate::grid::{Boundaries, FaceBc};
use crate::solver::{HelmholtzMethod, RELAX_TOL};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// How the time step is chosen.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub enum StepControl {
    /// Always this Δt.
    Fixed(f64),
    /// Δt = min(dt_max, cfl·h / Σ max|u|).
    Cfl {
        /// Target Courant number.
        cfl: f64,
        /// Upper bound.
        dt_max: f64,
    },
}

/// When the run ends.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub enum RunLength {
    /// At this simulated time.
    Until(f64),
    /// After this many steps.
    Steps(u64),
}

/// The validated `[collisions]`, `[dem]` and `[lubrication]` tables.
#[derive(Clone, Debug)]
pub struct ContactParams {
    /// The force law (`[collisions]`).
    pub model: ContactModel,
    /// DEM sub-stepping while contacts are active (`[dem]`), else `None`.
    pub sub_steps: Option<SubStepParams>,
    /// With `[dem]`: what the fluid and the multiplier follow after the sub-steps
    /// (`dem.coupling`, default by contact model: [`SubStepCoupling::default_for`]).
    pub coupling: SubStepCoupling,
    /// Overlap / radius beyond which the run stops (`dem.max_overlap_ratio`; 0.25 without
    /// `[dem]`, as [`dem_collisions::SubStepConfig`]'s default).
    pub max_overlap_ratio: f64,
    /// The lubrication correction (`[lubrication]`), else `None`.
    pub lubrication: Option<Lubrication>,
}

/// Overlap / radius beyond which a run without `[dem]` stops: the sub-stepper's default.
pub const DEFAULT_MAX_OVERLAP_RATIO: f64 = 0.25;

/// A validated scene.
#[derive(Clone, Debug)]
pub struct SceneParams {
    /// The file it came from (for messages and relative paths).
    pub path: PathBuf,
    /// Free text (`title`).
    pub title: Option<String>,
    /// Every key the scene sets (after `--set`), as dotted key → its value as JSON text
    /// (`"grid.h" → "0.01"`; absent keys left out): what the run was asked for, in the user's
    /// words, for records that must name keys (a checkpoint's scene fingerprint).
    pub keys: std::collections::BTreeMap<String, String>,
    /// 2 or 3.
    pub dimension: usize,
    /// Cells per axis (trailing 1 in 2D).
    pub cells: [usize; 3],
    /// Cell size.
    pub h: f64,
    /// Lower corner.
    pub origin: [f64; 3],
    /// Face conditions.
    pub boundaries: Boundaries,
    /// Fluid constants.
    pub fluid: FluidParams,
    /// Gravity.
    pub gravity: [f64; 3],
    /// Time-step choice.
    pub step: StepControl,
    /// Run length.
    pub length: RunLength,
    /// Courant number above which a step is an error.
    pub cfl_limit: f64,
    /// Retries of a step whose guard tripped (0: stop), and the cut of each.
    pub retries: u32,
    /// Factor by which each retry cuts the step.
    pub retry_factor: f64,
    /// Initial velocity.
    pub initial: InitialConfig,
    /// Verify every solve.
    pub verify_solves: bool,
    /// Viscous solve method (`solver.viscous`).
    pub viscous_method: HelmholtzMethod,
    /// Relaxation tolerance (`solver.tolerance`).
    pub relax_tol: f64,
    /// History interval (None: every step).
    pub output_interval: Option<f64>,
    /// A history row every N steps (`output.every_steps`; excludes `output_interval`).
    pub output_every_steps: Option<u64>,
    /// Relative rate per unit time below which the run counts as steady and stops
    /// (`time.steady`).
    pub steady: Option<f64>,
    /// Interval between field frames (None: no frames).
    pub frame_interval: Option<f64>,
    /// Field frames at these times (ascending; empty: none).
    pub frame_times: Vec<f64>,
    /// Format of the field frames.
    pub frame_format: FrameFormat,
    /// Checkpoint every N steps.
    pub checkpoint_every_steps: Option<u64>,
    /// Checkpoint every T wall-clock seconds.
    pub checkpoint_every_seconds: Option<f64>,
    /// Keep the checkpoints at multiples of N steps (beyond the newest two).
    pub checkpoint_keep_every_steps: Option<u64>,
    /// OpenFOAM copies of the frames (`output.foam`), else `None`.
    pub foam_output: Option<FoamOutputConfig>,
    /// The particles (`[particles]`), else `None`: a fluid-only run.
    pub particles: Option<ParticlesParams>,
    /// Contacts, DEM sub-steps and lubrication (`[collisions]`, `[dem]`, `[lubrication]`),
    /// else `None`.
    pub contacts: Option<ContactParams>,
}

/// Bytes per cell of the fluid arrays: about 6·D + 4 arrays of f64 (velocity, its history
/// and scratch per component, pressure and its scratch).
fn grid_bytes(cells: &[usize; 3], dim: usize) -> f64 {
    let ncell: f64 = cells.iter().map(|&n| n as f64).product();
    ncell * 8.0 * (6 * dim + 4) as f64
}

fn vec3(v: &[f64], dim: usize, key: &str, path: &Path) -> Result<[f64; 3], SceneError> {
    if v.len() != dim {
        return Err(SceneError::Invalid {
            path: path.into(),
            key: key.into(),
            message: format!("expected {dim} components (the box has {dim}), got {}", v.len()),
        });
    }
    let mut o = [0.0; 3];
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(SceneError::Invalid { path: path.into(), key: key.into(), message: format!("component {i} is not finite") });
        }
        o[i] = *x;
    }
    Ok(o)
}

impl SceneParams {
    /// Check every value and derive the numbers the model is built from.
    pub fn validate(cfg: SceneConfig, path: &Path) -> Result<Self, SceneError> {
        let inv = |key: &str, message: String| SceneError::Invalid { path: path.into(), key: key.into(), message };
        let g = &cfg.grid;
        let dim = g.extent.len();
        if dim != 2 && dim != 3 {
            return Err(inv("grid.box", format!("expected 2 or 3 extents, got {}", g.extent.len())));
        }
        for (a, &l) in g.extent.iter().enumerate() {
            if !(l.is_finite() && l > 0.0) {
                return Err(inv("grid.box", format!("extent {a} must be a positive number, got {l}")));
            }
        }
        let origin = match &g.origin {
            Some(o) => vec3(o, dim, "grid.origin", path)?,
            None => [0.0; 3],
        };
        let mut cells = [1usize; 3];
        let h;
        match (&g.cells, g.h) {
            (Some(_), Some(_)) => return Err(inv("grid", "give either `cells` or `h`, not both".into())),
            (None, None) => return Err(inv("grid", "missing `cells` (cells per axis) or `h` (cell size)".into())),
            (Some(c), None) => {
                if c.len() != dim {
                    return Err(inv("grid.cells", format!("expected {dim} numbers (one per box extent), got {}", c.len())));
                }
                for (a, &n) in c.iter().enumerate() {
                    if n < 2 {
                        return Err(inv("grid.cells", format!("axis {a}: at least 2 cells needed, got {n}")));
                    }
                    cells[a] = n;
                }
                h = g.extent[0] / c[0] as f64;
                for a in 1..dim {
                    let ha = g.extent[a] / c[a] as f64;
                    if ((ha - h) / h).abs() > 1e-9 {
                        return Err(inv(
                            "grid.cells",
                            format!("cells must be cubic: box/cells is {h} along x but {ha} along axis {a}"),
                        ));
                    }
                }
            }
            (None, Some(hh)) => {
                if !(hh.is_finite() && hh > 0.0) {
                    return Err(inv("grid.h", format!("must be a positive number, got {hh}")));
                }
                for a in 0..dim {
                    let n = (g.extent[a] / hh).round();
                    if n < 2.0 || ((n * hh - g.extent[a]) / g.extent[a]).abs() > 1e-6 {
                        return Err(inv(
                            "grid.h",
                            format!("box extent {} along axis {a} is not a whole number (≥ 2) of cells of size {hh}", g.extent[a]),
                        ));
                    }
                    cells[a] = n as usize;
                }
                h = hh;
            }
        }
        // Memory, before anything is allocated.
        let ncell: f64 = cells.iter().map(|&n| n as f64).product();
        let bytes = grid_bytes(&cells, dim);
        let usable = available_memory().map(|a| 0.9 * a as f64);
        if let Some(usable) = usable
            && bytes > usable {
                let avail = usable / 0.9;
                return Err(inv(
                    "grid",
                    format!(
                        "{} cells need about {:.1} GB, but only {:.1} GB of memory is available",
                        ncell,
                        bytes / 1e9,
                        avail / 1e9
                    ),
                ));
            }

        let f = &cfg.fluid;
        if !(f.density.is_finite() && f.density > 0.0) {
            return Err(inv("fluid.density", format!("must be > 0, got {}", f.density)));
        }
        if !(f.viscosity.is_finite() && f.viscosity > 0.0) {
            return Err(inv("fluid.viscosity", format!("must be > 0 (kinematic viscosity), got {}", f.viscosity)));
        }
        let body_force = match &f.body_force {
            Some(v) => vec3(v, dim, "fluid.body_force", path)?,
            None => [0.0; 3],
        };
        let gravity = match &f.gravity {
            Some(v) => vec3(v, dim, "fluid.gravity", path)?,
            None => [0.0; 3],
        };

        let boundaries = build_boundaries(cfg.boundaries.as_ref(), dim, &g.extent, path)?;

        let t = &cfg.time;
        let step = match (t.dt, t.cfl) {
            (Some(_), Some(_)) => return Err(inv("time", "give either a fixed `dt` or a `cfl` target, not both".into())),
            (Some(dt), None) => {
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(inv("time.dt", format!("must be > 0, got {dt}")));
                }
                StepControl::Fixed(dt)
            }
            (None, c) => {
                let cfl = c.unwrap_or(0.5);
                if !(cfl.is_finite() && cfl > 0.0 && cfl <= 1.0) {
                    return Err(inv("time.cfl", format!("must be in (0, 1], got {cfl}")));
                }
                let dt_max = t.dt_max.ok_or_else(|| inv("time.dt_max", "required with an adaptive (cfl) step".into()))?;
                if !(dt_max.is_finite() && dt_max > 0.0) {
                    return Err(inv("time.dt_max", format!("must be > 0, got {dt_max}")));
                }
                StepControl::Cfl { cfl, dt_max }
            }
        };
        let length = match (t.until, t.steps) {
            (Some(_), Some(_)) => return Err(inv("time", "give either `until` or `steps`, not both".into())),
            (None, None) => return Err(inv("time", "missing `until` (end time) or `steps`".into())),
            (Some(u), None) => {
                if !(u.is_finite() && u > 0.0) {
                    return Err(inv("time.until", format!("must be > 0, got {u}")));
                }
                RunLength::Until(u)
            }
            (None, Some(s)) => {
                if s == 0 {
                    return Err(inv("time.steps", "must be ≥ 1".into()));
                }
                RunLength::Steps(s)
            }
        };
        let cfl_limit = t.cfl_limit.unwrap_or(1.0);
        if !(cfl_limit.is_finite() && cfl_limit > 0.0) {
            return Err(inv("time.cfl_limit", format!("must be > 0, got {cfl_limit}")));
        }
        let retries = t.retries.unwrap_or(0);
        let retry_factor = t.retry_factor.unwrap_or(0.5);
        if !(retry_factor > 0.0 && retry_factor < 1.0) {
            return Err(inv("time.retry_factor", format!("must be in (0, 1), got {retry_factor}")));
        }
        if retries > 20 {
            return Err(inv("time.retries", format!("at most 20 cuts per step (2^-20 of the step), got {retries}")));
        }
        let initial = cfg.initial.clone().unwrap_or(InitialConfig::Rest {});
        match &initial {
            InitialConfig::Vortex { center, radius, .. } => {
                if center.len() < 2 {
                    return Err(inv("initial.center", "expected 2 coordinates (x, y)".into()));
                }
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(inv("initial.radius", format!("must be > 0, got {radius}")));
                }
            }
            InitialConfig::TaylorGreen { wavenumber: Some(k), .. } if !(k.is_finite() && *k > 0.0) => {
                return Err(inv("initial.wavenumber", format!("must be > 0, got {k}")));
            }
            _ => {}
        }
        let verify_solves = cfg.solver.as_ref().and_then(|s| s.verify).unwrap_or(true);
        let viscous_method = match cfg.solver.as_ref().and_then(|s| s.viscous) {
            None | Some(ViscousSolverConfig::Auto) => HelmholtzMethod::Auto,
            Some(ViscousSolverConfig::Transform) => HelmholtzMethod::Transform,
            Some(ViscousSolverConfig::Relaxation) => HelmholtzMethod::Relaxation,
        };
        let relax_tol = cfg.solver.as_ref().and_then(|s| s.tolerance).unwrap_or(RELAX_TOL);
        if !(relax_tol.is_finite() && relax_tol > 0.0 && relax_tol <= 1e-6) {
            return Err(inv("solver.tolerance", format!("must be in (0, 1e-6] (relative residual), got {relax_tol}")));
        }
        let output_interval = cfg.output.as_ref().and_then(|o| o.interval);
        if let Some(i) = output_interval
            && !(i.is_finite() && i > 0.0) {
                return Err(inv("output.interval", format!("must be > 0, got {i}")));
            }
        let output_every_steps = cfg.output.as_ref().and_then(|o| o.every_steps);
        match (output_interval, output_every_steps) {
            (Some(_), Some(_)) => {
                return Err(inv("output", "give either `interval` (simulated time) or `every_steps`, not both".into()));
            }
            (_, Some(0)) => return Err(inv("output.every_steps", "must be ≥ 1".into())),
            _ => {}
        }
        let steady = t.steady;
        if let Some(s) = steady
            && !(s.is_finite() && s > 0.0)
        {
            return Err(inv("time.steady", format!("must be > 0 (relative change per unit time), got {s}")));
        }
        let frame_interval = cfg.output.as_ref().and_then(|o| o.frames);
        if let Some(i) = frame_interval
            && !(i.is_finite() && i > 0.0) {
                return Err(inv("output.frames", format!("must be > 0 (simulated time between frames), got {i}")));
            }
        let frame_times = cfg.output.as_ref().and_then(|o| o.frame_times.clone()).unwrap_or_default();
        for (i, t) in frame_times.iter().enumerate() {
            if !(t.is_finite() && *t >= 0.0) || (i > 0 && *t <= frame_times[i - 1]) {
                return Err(inv("output.frame_times", format!("expected ascending simulated times ≥ 0, got {frame_times:?}")));
            }
        }
        check_intervals(&step, &length, output_interval, frame_interval, path)?;
        let frame_format = cfg.output.as_ref().and_then(|o| o.format).unwrap_or_default();
        let ck = cfg.checkpoint.clone().unwrap_or_default();
        if ck.every_steps == Some(0) {
            return Err(inv("checkpoint.every_steps", "must be ≥ 1".into()));
        }
        if let Some(t) = ck.every_seconds
            && !(t.is_finite() && t > 0.0) {
                return Err(inv("checkpoint.every_seconds", format!("must be > 0, got {t}")));
            }
        match (ck.keep_every_steps, ck.every_steps) {
            (Some(0), _) => return Err(inv("checkpoint.keep_every_steps", "must be ≥ 1".into())),
            (Some(k), Some(n)) if k % n != 0 => {
                return Err(inv("checkpoint.keep_every_steps", format!("must be a multiple of checkpoint.every_steps = {n} (no checkpoint falls on step {k} otherwise), got {k}")))
            }
            _ => {}
        }
        let particles = match &cfg.particles {
            Some(pc) => {
                let ctx = ParticlesContext {
                    scene_dir: path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")),
                    memory_budget: usable.map(|u| u - bytes),
                };
                let pp = match dim {
                    2 => pc.validate::<D2>(&MacGrid::<D2>::new(&cells, h, &origin), &boundaries, ctx),
                    _ => pc.validate::<D3>(&MacGrid::<D3>::new(&cells, h, &origin), &boundaries, ctx),
                };
                Some(pp.map_err(|error| SceneError::Particles { path: path.into(), error })?)
            }
            None => None,
        };
        let contacts = validate_contacts(&cfg, particles.as_ref(), h, f.density, f.viscosity, dim, path)?;
        let mut keys = std::collections::BTreeMap::new();
        if let Ok(v) = serde_json::to_value(&cfg) {
            flatten_keys("", &v, &mut keys);
        }
        Ok(Self {
            keys,
            title: cfg.title.clone(),
            foam_output: cfg.output.as_ref().and_then(|o| o.foam.clone()),
            particles,
            contacts,
            checkpoint_every_steps: ck.every_steps,
            checkpoint_every_seconds: ck.every_seconds,
            checkpoint_keep_every_steps: ck.keep_every_steps,
            frame_interval,
            frame_times,
            frame_format,
            path: path.into(),
            dimension: dim,
            cells,
            h,
            origin,
            boundaries,
            fluid: FluidParams { density: f.density, viscosity: f.viscosity, body_force },
            gravity,
            step,
            length,
            cfl_limit,
            retries,
            retry_factor,
            initial,
            verify_solves,
            viscous_method,
            relax_tol,
            output_interval,
            output_every_steps,
            steady,
        })
    }

    /// Estimated memory of the fluid arrays, bytes.
    pub fn grid_memory_estimate(&self) -> f64 {
        grid_bytes(&self.cells, self.dimension)
    }

    /// Estimated memory of the particles and their footprints, bytes (0 without particles).
    pub fn particle_memory_estimate(&self) -> f64 {
        self.particles.as_ref().map_or(0.0, |p| p.memory_estimate(self.h, self.dimension))
    }

    /// Estimated memory of the run, bytes: the fluid arrays, the particles and their footprints.
    pub fn memory_estimate(&self) -> f64 {
        self.grid_memory_estimate() + self.particle_memory_estimate()
    }
}

/// The leaves of `v` as dotted keys (`grid.h`) → JSON text; nulls left out.
fn flatten_keys(prefix: &str, v: &serde_json::Value, out: &mut std::collections::BTreeMap<String, String>) {
    match v {
        serde_json::Value::Null => {}
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten_keys(&key, x, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}

/// `[collisions]`, `[dem]` and `[lubrication]` into [`ContactParams`], with the tables they
/// need: collisions need particles; lubrication needs collisions and excludes `[dem]`.
fn validate_contacts(
    cfg: &SceneConfig,
    particles: Option<&ParticlesParams>,
    h: f64,
    density: f64,
    viscosity: f64,
    dim: usize,
    path: &Path,
) -> Result<Option<ContactParams>, SceneError> {
    let inv = |key: &str, message: &str| SceneError::Invalid { path: path.into(), key: key.into(), message: message.into() };
    let coll = |error| SceneError::Collisions { path: path.into(), error };
    let Some(c) = &cfg.collisions else {
        if cfg.lubrication.is_some() {
            return Err(inv("lubrication", "a [lubrication] table needs [particles] and [collisions] tables (the contact model keeps the surfaces apart)"));
        }
        if cfg.dem.is_some() {
            return Err(inv("dem", "a [dem] table needs a [collisions] table (the sub-steps integrate its contacts)"));
        }
        return Ok(None);
    };
    let model = c.validate("collisions").map_err(coll)?;
    let Some(particles) = particles else {
        return Err(inv("collisions", "a [collisions] table needs a [particles] table"));
    };
    let coupling = cfg.dem.as_ref().and_then(|d| d.coupling).unwrap_or(SubStepCoupling::default_for(&model));
    let sub_steps = match &cfg.dem {
        Some(d) => Some(d.validate("dem").map_err(coll)?),
        None => None,
    };
    let max_overlap_ratio = sub_steps.as_ref().map_or(DEFAULT_MAX_OVERLAP_RATIO, |s| s.max_overlap_ratio);
    let lubrication = match (&cfg.lubrication, &sub_steps) {
        (None, _) => None,
        (Some(_), Some(_)) => {
            return Err(inv(
                "lubrication",
                "not supported with [dem] sub-steps (the correction is taken implicitly in the DLM step); remove one of the two tables",
            ));
        }
        (Some(l), None) => {
            let r_min = particles.particles.iter().map(|q| q.radius).fold(f64::INFINITY, f64::min);
            let shift = crate::particles::lubrication::default_resolved_shift(particles.boundary, dim);
            Some(l.validate(h, density, viscosity, r_min, shift).map_err(|error| SceneError::Particles { path: path.into(), error })?)
        }
    };
    Ok(Some(ContactParams { model, sub_steps, coupling, max_overlap_ratio, lubrication }))
}

/// Most output (or frame) times a run may count to its end: far more rows or frames than any
/// disk holds (10⁹ history rows are about 100 GB), and few enough that counting them costs the
/// run seconds at most.
pub const MAX_OUTPUT_TIMES: f64 = 1e9;

/// Output and frame intervals that the run can honour. The run advances its next output time
/// by whole intervals (`next += interval` until it passes the current time), so an interval
/// below the floating-point spacing at the end time never advances it and the run hangs, and a
/// tiny interval spends the run counting output times: refuse an interval that does not advance
/// the output time at the end of the run, or that gives more than [`MAX_OUTPUT_TIMES`] of them.
/// An interval below the time step is honoured as one row (or frame) per step.
fn check_intervals(
    step: &StepControl,
    length: &RunLength,
    output_interval: Option<f64>,
    frame_interval: Option<f64>,
    path: &Path,
) -> Result<(), SceneError> {
    let inv = |key: &str, message: String| SceneError::Invalid { path: path.into(), key: key.into(), message };
    // The end time of a run of N steps: N times the largest step it can take.
    let t_end = match (*length, *step) {
        (RunLength::Until(t), _) => t,
        (RunLength::Steps(n), StepControl::Fixed(dt)) => n as f64 * dt,
        (RunLength::Steps(n), StepControl::Cfl { dt_max, .. }) => n as f64 * dt_max,
    };
    let rows = "use a larger interval, or output.every_steps = 1 for a row every step";
    let frames = "use a larger interval, or output.frame_times for frames at given times";
    for (key, value, hint) in [("output.interval", output_interval, rows), ("output.frames", frame_interval, frames)] {
        let Some(i) = value else { continue };
        let count = t_end / i;
        if t_end + i <= t_end || count > MAX_OUTPUT_TIMES {
            return Err(inv(
                key,
                format!(
                    "{i:e} is too small: reaching t = {t_end:e} would take {count:.1e} output times (at most {MAX_OUTPUT_TIMES:e}), \
                     or the output time does not advance at all in floating point; {hint}"
                ),
            ));
        }
    }
    Ok(())
}

fn build_boundaries(cfg: Option<&BoundariesConfig>, dim: usize, extent: &[f64], path: &Path) -> Result<Boundaries, SceneError> {
    let def = BoundariesConfig::default();
    let cfg = cfg.unwrap_or(&def);
    let names = [["x-lo", "x-hi"], ["y-lo", "y-hi"], ["z-lo", "z-hi"]];
    let given = [[&cfg.x_lo, &cfg.x_hi], [&cfg.y_lo, &cfg.y_hi], [&cfg.z_lo, &cfg.z_hi]];
    let mut b = Boundaries::closed();
    for a in 0..3 {
        for s in 0..2 {
            let key = format!("boundaries.{}", names[a][s]);
            let face = given[a][s].as_ref();
            if a >= dim {
                if face.is_some() {
                    return Err(SceneError::Invalid { path: path.into(), key, message: format!("the box is {dim}D: no such face") });
                }
                continue;
            }
            let face = face.or(cfg.default.as_ref());
            b.faces[a][s] = match face {
                None => FaceBc::Wall { velocity: [0.0; 3] },
                Some(FaceConfig::Wall { velocity }) => FaceBc::Wall {
                    velocity: match velocity {
                        Some(v) => vec3(v, dim, &format!("{key}.velocity"), path)?,
                        None => [0.0; 3],
                    },
                },
                Some(FaceConfig::Inflow { velocity, profile, ramp }) => {
                    if let Some(r) = ramp
                        && !(r.is_finite() && *r > 0.0) {
                            return Err(SceneError::Invalid { path: path.into(), key: format!("{key}.ramp"), message: format!("must be > 0, got {r}") });
                        }
                    FaceBc::Inflow {
                        velocity: vec3(velocity, dim, &format!("{key}.velocity"), path)?,
                        profile: profile.unwrap_or_default(),
                        ramp: *ramp,
                    }
                }
                Some(FaceConfig::Outflow {}) => FaceBc::Outflow,
                Some(FaceConfig::Periodic {}) => FaceBc::Periodic,
            };
        }
        let per = [matches!(b.faces[a][0], FaceBc::Periodic), matches!(b.faces[a][1], FaceBc::Periodic)];
        if a < dim && per[0] != per[1] {
            return Err(SceneError::Invalid {
                path: path.into(),
                key: format!("boundaries.{}", if per[0] { names[a][1] } else { names[a][0] }),
                message: format!("axis {} is periodic on one face only: set both {} and {} periodic", ["x", "y", "z"][a], names[a][0], names[a][1]),
            });
        }
    }
    // Net inflow through the box must vanish unless some face is an outflow.
    let any_outflow = (0..dim).any(|a| (0..2).any(|s| matches!(b.faces[a][s], FaceBc::Outflow)));
    if !any_outflow {
        let mut flux = 0.0;
        for a in 0..dim {
            for s in 0..2 {
                if let FaceBc::Inflow { velocity, .. } = &b.faces[a][s] {
                    let area: f64 = (0..dim).filter(|&d| d != a).map(|d| extent[d]).product();
                    flux += area * if s == 0 { velocity[a] } else { -velocity[a] };
                }
            }
        }
        if flux.abs() > 1e-12 {
            return Err(SceneError::Invalid {
                path: path.into(),
                key: "boundaries".into(),
                message: format!("the inflows carry a net flux ({flux:.3e} volume per time) into a box with no outflow face; incompressible flow needs zero"),
            });
        }
    }
    Ok(b)
}

/// `MemAvailable` from /proc/meminfo, bytes (None where unknown).
fn available_memory() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = s.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
