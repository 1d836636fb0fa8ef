//! `summary.json`: what ran, what it cost, and the diagnostics.

use super::Simulation;
use dem_collisions::Dim;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The Courant number above which a long run should not sit: centred advection stepped by
/// Adams–Bashforth 2 amplifies its grid-scale modes by about c⁴/4 per step, which only the
/// viscous term damps (docs/seed-fluidization-1204.md: S1 at 0.8–1.0 grew a slot-normal mode;
/// at 0.4 it settled). `dlm run` warns when steps ran above it.
pub const CFL_ADVICE: f64 = 0.5;

/// Particle Courant number |V| Δt / h above which `dlm run` warns that free particles' speeds
/// carry a step error of more than a few percent with the volume-fraction surface (the warning is
/// given for it only): ten Cate E1 at
/// 16 cells per diameter settles 0.020 m/s faster per unit of u∞Δt/h, +2.8 % at 0.05, and E2
/// +2.2 % between 0.1 and 0.025 (docs/accuracy.md, "The step error of a moving particle").
pub const PARTICLE_COURANT_ADVICE: f64 = 0.05;

/// Running extremes over a run.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Diagnostics {
    /// Largest |∇·u| after a step, over every step of the run (1/s); the initial state (which
    /// may not be divergence-free, e.g. an inflow face against fluid at rest) does not count.
    /// With particles it is measured after the DLM step, whose rigid blending at the particle
    /// edges is not divergence-free (the next projection removes it); without particles it is
    /// the projection's residual.
    pub max_divergence: f64,
    /// Largest Courant number of a step.
    pub max_cfl: f64,
    /// Steps taken at a Courant number above [`CFL_ADVICE`] (since the run began, resumes
    /// included).
    #[serde(default)]
    pub steps_above_cfl_advice: u64,
    /// Largest relative residual of a verified linear solve.
    pub max_solve_residual: Option<f64>,
    /// Largest particle Reynolds number |V| d / ν.
    #[serde(default)]
    pub max_particle_reynolds: f64,
    /// Largest over the steps of the mean particle Reynolds number (mean |V| d / ν over the
    /// free particles), the seed's "averaged particle Reynolds number".
    #[serde(default)]
    pub max_mean_particle_reynolds: f64,
    /// Largest particle Courant number |V| Δt / h of a free particle at the end of a step: how
    /// many cells it moved. With the volume-fraction surface a settling particle's speed
    /// grows with it (about +1.4 % per 0.025 for ten Cate E1 at 16 cells per diameter; docs/
    /// accuracy.md); `dlm run` warns above [`PARTICLE_COURANT_ADVICE`] for that surface.
    #[serde(default)]
    pub max_particle_courant: f64,
    /// Largest rigidity residual after a DLM step.
    #[serde(default)]
    pub max_constraint_residual: f64,
    /// Largest overlap / radius between particles or with a wall.
    #[serde(default)]
    pub max_overlap_ratio: f64,
    /// Steps retried with a cut step after a guard tripped (scene `time.retries`).
    #[serde(default)]
    pub retries: Vec<RetryRecord>,
}

/// One retry of a step whose guard tripped.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct RetryRecord {
    /// The step being retried (steps taken before it).
    pub step: u64,
    /// Its start time.
    pub time: f64,
    /// The step size of the retry.
    pub dt: f64,
    /// What tripped.
    pub reason: String,
}

/// Outcome of the `time.steady` test.
#[derive(Clone, Debug, Serialize)]
pub struct SteadyReport {
    /// `time.steady`: relative rate per unit time.
    pub tolerance: f64,
    /// Whether the run stopped because it was steady (false: it hit `until`/`steps` first).
    pub reached: bool,
    /// The largest relative rate of the last step (see `monitor::SteadyMonitor`).
    pub last_rate: f64,
}

/// The contents of `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Scene file.
    pub scene: String,
    /// Scene title.
    pub title: Option<String>,
    /// "2d" or "3d".
    pub dimension: &'static str,
    /// Cells per axis.
    pub cells: Vec<usize>,
    /// Cell size.
    pub h: f64,
    /// Steps of the whole run (from step 0, over all its segments when it was resumed).
    pub steps: u64,
    /// Simulated time at the end (of the run, or of the last checkpoint while it goes on).
    pub time: f64,
    /// False in the summary written beside each checkpoint while the run goes on (so that a
    /// run stopped or killed has one up to its last checkpoint); true once the run has ended.
    pub complete: bool,
    /// Wall-clock seconds of the time loop, summed over the run's segments (each segment counted
    /// up to its last checkpoint when it was killed).
    pub wall_seconds: f64,
    /// wall_seconds / steps.
    pub seconds_per_step: f64,
    /// Rayon threads.
    pub threads: usize,
    /// Seconds per named stage, summed over the segments like `wall_seconds`.
    pub stages: BTreeMap<String, f64>,
    /// Extremes.
    pub diagnostics: Diagnostics,
    /// Box-mean fluid velocity at the end (superficial velocity, solid included; D components).
    pub mean_velocity: Vec<f64>,
    /// The `time.steady` test, when the scene sets it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steady: Option<SteadyReport>,
    /// Particles: count and final states.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub particles: Option<crate::particles::ParticleDiagnostics>,
}

impl RunSummary {
    /// Summarise a run of `steps` steps that took `wall` seconds.
    pub fn new<D: Dim>(sim: &Simulation<D>, steps: u64, wall: f64) -> Self {
        Self {
            scene: sim.params.path.display().to_string(),
            title: sim.params.title.clone(),
            dimension: D::NAME,
            cells: sim.params.cells[..D::N].to_vec(),
            h: sim.params.h,
            steps,
            time: sim.fluid.time,
            complete: true,
            wall_seconds: wall,
            seconds_per_step: if steps > 0 { wall / steps as f64 } else { 0.0 },
            threads: rayon::current_num_threads(),
            stages: sim.stages.0.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
            diagnostics: sim.diagnostics.clone(),
            mean_velocity: sim.mean_velocity()[..D::N].to_vec(),
            steady: None,
            particles: sim.particles.as_ref().map(|p| p.diagnostics()),
        }
    }

    /// Write as JSON, atomically (temporary file, then rename).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        crate::io::write_atomic(path, text.as_bytes())
    }
}
