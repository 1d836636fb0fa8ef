//! Validated scene numbers (`*Params`).

use super::config::*;
use super::SceneError;
use crate::fluid::FluidParams;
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

/// A validated scene.
#[derive(Clone, Debug)]
pub struct SceneParams {
    /// The file it came from (for messages and relative paths).
    pub path: PathBuf,
    /// The parsed configuration (kept for summaries).
    pub config: SceneConfig,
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
        // Memory, before anything is allocated: about 16 arrays of f64 per cell.
        let ncell: f64 = cells.iter().map(|&n| n as f64).product();
        let bytes = ncell * 8.0 * (6 * dim + 4) as f64;
        if let Some(avail) = available_memory()
            && bytes > 0.9 * avail as f64 {
                return Err(inv(
                    "grid",
                    format!(
                        "{} cells need about {:.1} GB, but only {:.1} GB of memory is available",
                        ncell,
                        bytes / 1e9,
                        avail as f64 / 1e9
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
        Ok(Self {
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
            config: cfg,
        })
    }

    /// Estimated memory of the fluid arrays, bytes.
    pub fn memory_estimate(&self) -> f64 {
        let ncell: f64 = self.cells.iter().map(|&n| n as f64).product();
        ncell * 8.0 * (6 * self.dimension + 4) as f64
    }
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
