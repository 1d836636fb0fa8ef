//! `dlm`: command-line front end. No physics here: it parses arguments, loads the scene,
//! dispatches once on its dimension and calls the library.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use dlm_core::scene::{self, SceneParams, StepControl};
use dlm_core::sim::Simulation;
use dlm_core::{D2, D3, Dim};
use indicatif::{ProgressBar, ProgressStyle};
use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

mod bed;
mod bench;
mod drag;
mod foam_case;
mod plot_cmd;
mod ranks;
mod frames;
mod movie;
mod render_cmd;

#[derive(Parser)]
#[command(name = "dlm", version, about = "Fully resolved particulate flow by DLM/FD")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Clone)]
struct SceneArgs {
    /// Override a scene value by its dotted key, e.g. `--set grid.h=0.01` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Rayon worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    threads: Option<u16>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (without SCENE: the embedded default scene).
    Run {
        /// Scene file (TOML).
        scene: Option<PathBuf>,
        /// Output folder (default: out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// End time (overrides the scene's time.until / time.steps).
        #[arg(long)]
        until: Option<f64>,
        /// Number of steps (overrides the scene's time.until / time.steps).
        #[arg(long, conflicts_with = "until")]
        steps: Option<u64>,
        /// Continue from the newest complete checkpoint in the output folder (the scene must be
        /// the same; see docs/reliability.md for the keys that may change).
        #[arg(long, conflicts_with = "overwrite")]
        resume: bool,
        /// Clear the results of an earlier run from the output folder first (without it, and
        /// without --resume, a folder holding results is refused).
        #[arg(long)]
        overwrite: bool,
        #[command(flatten)]
        args: SceneArgs,
    },
    /// Validate a scene and print the resolved set-up.
    Check {
        /// Scene file (TOML).
        scene: PathBuf,
        #[command(flatten)]
        args: SceneArgs,
    },
    /// Pour and settle a packed bed from a file with a `[bed]` table.
    Bed {
        /// Bed file (TOML with a `[bed]` table).
        file: PathBuf,
        /// Output folder (default: out/<file name>-bed).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Which program pours it.
        #[arg(long, value_enum, default_value = "builtin")]
        engine: bed::Engine,
        #[command(flatten)]
        args: SceneArgs,
    },
    /// Time a number of steps of a scene and print one JSON object: seconds per step and stage,
    /// the memory bandwidth (STREAM triad, measured after the steps) and the fluid step's time
    /// against its bytes-moved bound (docs/speed.md).
    Bench {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Timed steps (after one untimed warm-up step).
        #[arg(long, default_value_t = 20)]
        steps: u64,
        #[command(flatten)]
        args: SceneArgs,
    },
    /// PNG frames (a cell field with the particles) and history plots of a finished run.
    Render(render_cmd::RenderArgs),
    /// Write the DPMFoam (OpenFOAM v1912, unresolved CFD-DEM) twin of a 3D scene with particles.
    FoamCase(foam_case::FoamCaseArgs),
    /// Line plot (PNG or SVG) of columns of a CSV file, one line per group (e.g. per code), with
    /// title, axis names, legend, markers and log axes.
    Plot(plot_cmd::PlotArgs),
    /// Resolved drag of fixed random sphere arrays (a table of solid fractions, Reynolds numbers,
    /// resolutions, realisations) against the published closures: CSV and markdown report.
    DragArrays(drag::DragArraysArgs),
}

fn load(scene: Option<&Path>, set: &[String]) -> Result<SceneParams> {
    Ok(match scene {
        Some(p) => scene::load(p, set)?,
        None => scene::load_str(scene::DEFAULT_SCENE, Path::new("<embedded default scene>"), set)?,
    })
}

fn threads(args: &SceneArgs) -> Result<()> {
    if let Some(n) = args.threads {
        rayon::ThreadPoolBuilder::new().num_threads(n as usize).build_global().context("cannot set up the thread pool")?;
    }
    Ok(())
}

/// The signal that stopped the run (0: none yet); set by the handlers of [`stop_on_signals`].
static SIGNAL: AtomicUsize = AtomicUsize::new(0);

/// The signals that stop a run at the end of its step with a checkpoint: Ctrl-C, and what
/// `timeout`, Slurm, PBS and systemd send (SIGTERM) or a closed terminal (SIGHUP).
const STOP_SIGNALS: [(i32, &str); 3] = [(SIGINT, "SIGINT"), (SIGTERM, "SIGTERM"), (SIGHUP, "SIGHUP")];

/// Route the stop signals to `stop`; a second one exits at once with 128 + its number.
fn stop_on_signals(stop: &Arc<AtomicBool>) -> Result<()> {
    for (sig, name) in STOP_SIGNALS {
        // The shutdown must be registered first: it fires only when an earlier signal has set
        // the flag.
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, stop.clone()).with_context(|| format!("cannot install the {name} handler"))?;
        signal_hook::flag::register_usize(sig, &SIGNAL, sig as usize).with_context(|| format!("cannot install the {name} handler"))?;
        signal_hook::flag::register(sig, stop.clone()).with_context(|| format!("cannot install the {name} handler"))?;
    }
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    // Several MPI ranks (feature `mpi`, started by mpirun/srun): see ranks.rs.
    ranks::start();
    if let Err(e) = real_main(cli) {
        if let Some(dlm_core::sim::SimError::Interrupted { .. }) = e.downcast_ref::<dlm_core::sim::SimError>() {
            let sig = SIGNAL.load(Ordering::SeqCst) as i32;
            let name = STOP_SIGNALS.iter().find(|s| s.0 == sig).map_or("a stop request", |s| s.1);
            eprintln!("{e:#} ({name})");
            std::process::exit(128 + if sig > 0 { sig } else { SIGINT });
        }
        ranks::fail(&e);
        eprintln!("error: {e}");
        // Each cause once: a message that already quotes its cause is not followed by it again.
        let mut shown = e.to_string();
        for cause in e.chain().skip(1) {
            let text = cause.to_string();
            if !shown.contains(&text) {
                eprintln!("  caused by: {text}");
            }
            shown = text;
        }
        ranks::end();
        std::process::exit(1);
    }
    ranks::end();
}

fn real_main(cli: Cli) -> Result<()> {
    if !matches!(cli.command, Command::Run { .. } | Command::Bench { .. }) {
        ranks::one_rank_only()?;
    }
    match cli.command {
        Command::Run { scene, out, until, steps, resume, overwrite, args } => {
            if let Some(u) = until
                && !(u.is_finite() && u > 0.0) {
                    bail!("--until must be a positive time, got {u}");
                }
            if steps == Some(0) {
                bail!("--steps must be ≥ 1");
            }
            threads(&args)?;
            let params = load(scene.as_deref(), &args.set)?;
            let name = scene
                .as_deref()
                .and_then(|p| p.file_stem())
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_else(|| "default".into());
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(name));
            let out = ranks::output_folder(out, resume)?;
            if !resume {
                prepare_output(&out, overwrite)?;
            }
            let what = format!("{}: run stopped", params.path.display());
            let r = match params.dimension {
                2 => run::<D2>(params, &out, until, steps, resume),
                _ => run::<D3>(params, &out, until, steps, resume),
            }
            .context(what);
            ranks::finish(&out);
            r
        }
        Command::Check { scene, args } => {
            let params = scene::load(&scene, &args.set)?;
            check(&params);
            Ok(())
        }
        Command::Bed { file, out, engine, args } => {
            threads(&args)?;
            let name = file.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "bed".into());
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(format!("{name}-bed")));
            bed::run(&file, &out, engine, &args.set)
        }
        Command::Render(a) => render_cmd::run(a),
        Command::FoamCase(a) => foam_case::run(a),
        Command::Plot(a) => plot_cmd::run(a),
        Command::DragArrays(a) => drag::run(a),
        Command::Bench { scene, steps, args } => {
            if steps == 0 {
                bail!("--steps must be ≥ 1");
            }
            threads(&args)?;
            let params = scene::load(&scene, &args.set)?;
            let what = format!("{}: benchmark stopped", params.path.display());
            match params.dimension {
                2 => bench::<D2>(params, steps),
                _ => bench::<D3>(params, steps),
            }
            .context(what)
        }
    }
}

/// What a run writes into its output folder (and `dlm render` beside it).
const RUN_OUTPUTS: [&str; 7] = ["summary.json", "history.csv", "fluid.csv", "checkpoints", "vtk", "foam", "png"];

/// Refuse an output folder that holds an earlier run's results, or with `overwrite` remove them
/// (only what a run writes: other files in the folder are left alone).
fn prepare_output(out: &Path, overwrite: bool) -> Result<()> {
    let found: Vec<&str> = RUN_OUTPUTS.iter().copied().filter(|n| out.join(n).symlink_metadata().is_ok()).collect();
    if found.is_empty() {
        return Ok(());
    }
    if !overwrite {
        bail!(
            "{}: holds the results of an earlier run ({}); use --overwrite to clear them first, --resume to continue that run, or another --out",
            out.display(),
            found.join(", ")
        );
    }
    for n in found {
        let p = out.join(n);
        let r = if p.symlink_metadata().is_ok_and(|m| m.is_dir()) { std::fs::remove_dir_all(&p) } else { std::fs::remove_file(&p) };
        r.with_context(|| format!("--overwrite: cannot remove {}", p.display()))?;
    }
    Ok(())
}

fn check(p: &SceneParams) {
    let d = p.dimension;
    println!("scene:      {}", p.path.display());
    if let Some(t) = &p.title {
        println!("title:      {t}");
    }
    println!("dimension:  {d}D");
    println!("cells:      {:?} ({} cells)", &p.cells[..d], p.cells[..d].iter().product::<usize>());
    println!("h:          {}", p.h);
    match p.step {
        StepControl::Fixed(dt) => println!("dt:         {dt} (fixed)"),
        StepControl::Cfl { cfl, dt_max } => println!("dt:         adaptive, CFL {cfl}, at most {dt_max}"),
    }
    println!("run length: {:?}", p.length);
    println!("fluid:      density {}, viscosity {}, body force {:?}", p.fluid.density, p.fluid.viscosity, &p.fluid.body_force[..d]);
    let names = ["x", "y", "z"];
    for a in 0..d {
        for (s, side) in ["lo", "hi"].iter().enumerate() {
            println!("face {}-{side}:  {:?}", names[a], p.boundaries.faces[a][s]);
        }
    }
    println!("models:     fluid (MAC grid, AB2 + Crank-Nicolson, projection, transform solves)");
    if let Some(pp) = &p.particles {
        let bed = pp.bed.as_ref().map_or(String::new(), |b| format!(" (bed {})", b.display()));
        let surface = match pp.boundary {
            dlm_core::particles::SurfaceTreatment::VolumeFraction => "volume-fraction footprint",
            dlm_core::particles::SurfaceTreatment::Interpolated => "interpolated (sharp) surface",
            dlm_core::particles::SurfaceTreatment::Markers => "marker surface (regularised delta)",
        };
        println!("            particles (DLM/FD rigid projection, {surface}): {}{bed}", pp.particles.len());
    }
    if let Some(c) = &p.contacts {
        let name = c.model.name();
        let sub = c.sub_steps.as_ref().map_or("once per fluid step".to_string(), |d| {
            let coupling = match c.coupling {
                dem_collisions::SubStepCoupling::ActualMotion => "fluid follows the actual motion",
                dem_collisions::SubStepCoupling::TrialMotion => "multiplier follows the trial motion",
            };
            format!("DEM sub-steps of {}; {coupling}", d.dt)
        });
        println!("            collisions: {name}, {sub}");
        if let Some(l) = &c.lubrication {
            println!(
                "            lubrication: film correction below {} h (roughness {} R*), implicit in the DLM step",
                l.cutoff / p.h,
                l.roughness
            );
        }
    }
    println!(
        "memory:     about {:.1} MB (grid {:.1} MB, particles and footprints {:.1} MB)",
        p.memory_estimate() / 1e6,
        p.grid_memory_estimate() / 1e6,
        p.particle_memory_estimate() / 1e6
    );
}

fn progress(total: Option<u64>) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total.unwrap_or(1000));
    pb.set_style(
        ProgressStyle::with_template("{bar:30} {percent:>3}% step {msg} [{elapsed_precise} < {eta_precise}]")
            .expect("valid template"),
    );
    pb
}

fn run<D: Dim>(params: SceneParams, out: &Path, until: Option<f64>, steps: Option<u64>, resume: bool) -> Result<()> {
    let end_time = until.or(match params.length {
        scene::RunLength::Until(t) if steps.is_none() => Some(t),
        _ => None,
    });
    let end_steps = steps.or(match params.length {
        scene::RunLength::Steps(s) if until.is_none() => Some(s),
        _ => None,
    });
    let mut sim = Simulation::<D>::build(params)?;
    ranks::distribute(&mut sim)?;
    let volume_fraction = sim.particles.as_ref().is_some_and(|p| p.boundary == dlm_core::particles::SurfaceTreatment::VolumeFraction);
    if let Some(p) = &sim.particles {
        let free = p.particles.iter().filter(|q| q.motion.is_free()).count();
        if p.boundary == dlm_core::particles::SurfaceTreatment::Interpolated && free > 0 {
            eprintln!(
                "warning: particles.boundary = \"interpolated\" with {free} free particle(s): validated for fixed and \
                 prescribed bodies; for free ones it is experimental: free particles may settle slow or spin up and \
                 diverge (docs/accuracy.md, \"The sharp-interface surface\"; docs/surface-study.md)"
            );
        }
    }
    // Ctrl-C, SIGTERM, SIGHUP: stop at the end of the step, write a checkpoint and the summary,
    // exit 130 / 143 / 129 (a second signal exits at once).
    let stop = Arc::new(AtomicBool::new(false));
    stop_on_signals(&stop)?;
    sim.stop = Some(stop);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create the output folder {}", out.display()))?;
    // On every rank: with the stencils split among ranks each frame is gathered (all ranks), and
    // written by rank 0.
    let mut frames = frames::FrameWriter::new(&sim, out, resume, ranks::is_root());
    let pb = progress(Some(1000));
    let t0 = sim.fluid.time;
    let wall = std::time::Instant::now();
    let summary = sim.run(out, end_time, end_steps, resume, |s, info| {
        if let Some(f) = frames.as_mut() {
            f.observe(s)?;
        }
        let Some(info) = info else { return Ok(()) };
        let frac = match (end_time, end_steps) {
            (Some(e), _) => (s.fluid.time - t0) / (e - t0),
            (_, Some(n)) => info.step as f64 / n as f64,
            _ => 1.0,
        };
        pb.set_position((frac * 1000.0) as u64);
        let per = wall.elapsed().as_secs_f64() / info.step.max(1) as f64;
        pb.set_message(format!("{} t={:.4} dt={:.2e} {:.3}s/step", info.step, info.time, info.dt, per));
        Ok(())
    })?;
    pb.finish_and_clear();
    if summary.steady.as_ref().is_some_and(|s| s.reached)
        && let Some(f) = frames.as_mut()
    {
        f.finish(&sim).map_err(|e| anyhow::anyhow!("output failed after the steady stop: {e}"))?;
    }
    if !ranks::is_root() {
        return Ok(());
    }
    eprintln!(
        "{} steps to t = {:.6} in {:.1} s ({:.4} s/step, {} threads); max divergence {:.2e}, max CFL {:.3}; output in {}",
        summary.steps,
        summary.time,
        summary.wall_seconds,
        summary.seconds_per_step,
        summary.threads,
        summary.diagnostics.max_divergence,
        summary.diagnostics.max_cfl,
        out.display()
    );
    let above = summary.diagnostics.steps_above_cfl_advice;
    if above > 0 && exceeds_advice(summary.diagnostics.max_cfl, dlm_core::sim::CFL_ADVICE) {
        eprintln!(
            "warning: {above} step(s) ran at a Courant number above {} (largest {:.3}): the centred advection, stepped by \
             Adams–Bashforth 2, can amplify grid-scale modes there over a long run; if one grows, set time.cfl = 0.4 (with \
             time.dt_max). With stiff undamped contacts, a smaller step can instead feed their ringing (docs/seed-fluidization-1204.md, \
             \"Slot ringing\")",
            dlm_core::sim::CFL_ADVICE,
            summary.diagnostics.max_cfl
        );
    }
    let moved = summary.diagnostics.max_particle_courant;
    if volume_fraction && exceeds_advice(moved, dlm_core::sim::PARTICLE_COURANT_ADVICE) {
        eprintln!(
            "warning: a free particle moved up to {moved:.3} cells per step (|V| dt / h, summary.json max_particle_courant): \
             with the volume-fraction surface a moving particle's speed carries a step error that grows with it \
             (docs/accuracy.md, \"The step error of a moving particle\"); where settling speeds matter to a few percent, \
             keep it below {} (time.dt, or time.cfl with time.dt_max)",
            dlm_core::sim::PARTICLE_COURANT_ADVICE
        );
    }
    Ok(())
}

/// Relative margin by which a measured Courant number must exceed its advice before `dlm run`
/// warns: a step chosen by `time.cfl = c` has Courant number c only up to the round-off of
/// dt = c / (Σ|u|/h) (0.5000000000000001 for c = 0.5) and the stretch of a last step by up to
/// 1e-9 to land on the end time; 1e-6 is far above both and far below any excess that matters.
const ADVICE_RTOL: f64 = 1e-6;

/// Whether `value` exceeds `advice` by more than round-off ([`ADVICE_RTOL`]).
fn exceeds_advice(value: f64, advice: f64) -> bool {
    value > advice * (1.0 + ADVICE_RTOL)
}

fn bench<D: Dim>(params: SceneParams, steps: u64) -> Result<()> {
    let cells: Vec<usize> = params.cells[..D::N].to_vec();
    let mut sim = Simulation::<D>::build(params)?;
    ranks::distribute(&mut sim)?;
    let dt = sim.next_dt(None);
    sim.step(dt)?;
    sim.stages = Default::default();
    let start = std::time::Instant::now();
    let mut sweeps = None;
    for _ in 0..steps {
        let dt = sim.next_dt(None);
        sweeps = sim.step(dt)?.fluid.viscous_sweeps;
    }
    let wall = start.elapsed().as_secs_f64();
    let per_step = |k: &str| sim.stages.0.get(k).copied().unwrap_or(0.0) / steps as f64;
    let stages: serde_json::Map<String, serde_json::Value> =
        sim.stages.0.keys().map(|k| (k.to_string(), serde_json::json!(per_step(k)))).collect();
    // The yardstick (docs/speed.md "Bytes moved"): bandwidth measured now, with this pool.
    let bandwidth = bench::triad_bandwidth();
    let bytes = bench::fluid_bytes(&cells, sweeps.is_some());
    let fluid_bytes: f64 = bytes.iter().map(|b| b.1).sum();
    let fluid_seconds: f64 = bytes.iter().map(|b| per_step(b.0)).sum();
    let by_stage: serde_json::Map<String, serde_json::Value> = bytes
        .iter()
        .map(|&(k, b)| (k.to_string(), serde_json::json!({"bytes": b, "ratio": per_step(k) / (b / bandwidth)})))
        .collect();
    let out = serde_json::json!({
        "scene": sim.params.path.display().to_string(),
        "cells": cells,
        "threads": rayon::current_num_threads(),
        "ranks": ranks::rank_size().1,
        "steps": steps,
        "seconds_per_step": wall / steps as f64,
        "stage_seconds_per_step": stages,
        // With the stencils split among ranks: what rank 0 sends in the step's three halo
        // exchanges (the relaxation solves' wider halos not included).
        "halo_per_step": sim.fluid.halo_traffic().map(|(values, messages)| serde_json::json!({ "bytes_sent": 8 * values, "messages": messages })),
        "triad_bandwidth_bytes_per_second": bandwidth,
        "fluid_seconds_per_step": fluid_seconds,
        "fluid_bytes_per_step": fluid_bytes,
        "fluid_bytes_bound_seconds": fluid_bytes / bandwidth,
        "fluid_ratio_to_bytes_bound": fluid_seconds / (fluid_bytes / bandwidth),
        "fluid_bytes_by_stage": by_stage,
        "viscous_solver": match sweeps {
            Some(k) => format!("relaxation, {k} sweeps"),
            None => "transform".to_string(),
        },
    });
    if ranks::is_root() {
        println!("{}", serde_json::to_string_pretty(&out)?);
    }
    Ok(())
}
