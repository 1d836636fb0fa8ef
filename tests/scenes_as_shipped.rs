//! Every scene shipped in `scenes/` and `scenes/stability/` runs as it stands through the real
//! `dlm` binary (`dlm run`, or `dlm bed` for the `[bed]` files), reduced where the full run is
//! long by a stated `--steps N` that keeps every value of the scene, grid included (or, for a
//! pour, `--set bed.max_time=T`, with `--set bed.n_particles=N` where the pour is of more than
//! its first insertion), and, where its comment names a reference value and the whole run is
//! cheap, it reproduces that value within a stated tolerance; the other scenes' comments say what
//! their full runs give. A scene added to the folders without an entry here fails
//! `every_scene_is_covered`. The whole file takes about 15 s of CPU.
//!
//! Scenes whose `[particles.bed]` points at a generated bed file get a bed poured here from the
//! shipped bed file that makes it (reduced as stated), passed by `--set particles.bed.file=…`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `dlm ARGS` on one thread; panics with its stderr when it fails.
fn dlm(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_dlm")).args(args).arg("--threads").arg("1").output().expect("dlm runs");
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "dlm {args:?} failed:\n{err}");
    assert!(!err.contains("panicked"), "dlm {args:?} panicked:\n{err}");
    err
}

/// `dlm run scenes/FILE --out TMP EXTRA…`; returns summary.json.
fn run(file: &str, extra: &[&str], tmp: &Path) -> serde_json::Value {
    let scene = root().join("scenes").join(file);
    let out = tmp.join("run");
    let mut args = vec!["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    dlm(&args);
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// `dlm run … --steps N`: the run takes exactly N steps and stays finite.
fn run_steps(file: &str, steps: u64, extra: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let n = steps.to_string();
    let mut args = vec!["--steps", n.as_str()];
    args.extend_from_slice(extra);
    let s = run(file, &args, tmp.path());
    assert_eq!(s["steps"].as_u64(), Some(steps), "{file}: {s}");
    let time = s["time"].as_f64().unwrap();
    assert!(time.is_finite() && time > 0.0, "{file}: time {time}");
    assert!(s["mean_velocity"].as_array().unwrap().iter().all(|v| v.as_f64().is_some_and(f64::is_finite)), "{file}: {s}");
}

/// `dlm bed scenes/FILE --out DIR --set SET…`; returns the bed dump's path.
fn pour(file: &str, set: &[&str], dir: &Path) -> PathBuf {
    let bed = root().join("scenes").join(file);
    let mut args = vec!["bed", bed.to_str().unwrap(), "--out", dir.to_str().unwrap()];
    for s in set {
        args.extend(["--set", s]);
    }
    dlm(&args);
    let dump = dir.join("bed.dump");
    assert!(dump.is_file(), "{file}: no bed.dump");
    dump
}

/// Each shipped scene and how this file covers it.
const COVERED: &[(&str, &str)] = &[
    ("array-sphere-0216.toml", "array_sphere_0216_gives_zick_and_homsy (whole run, K within 2.5 %)"),
    ("bed-fluidization-150.toml", "fluidization_150_on_its_bed (pour to 0.12 s: every sphere inserted)"),
    ("bed-homogeneous.toml", "fluidization_homogeneous_on_its_bed (pour to 0.12 s: every sphere inserted)"),
    ("bed-seed-fluidization-1204.toml", "seed_fluidization_1204_runs_as_it_stands (320 spheres poured for 0.02 s)"),
    ("bed-seed-s1.toml", "seed_s1_bed_pours (320 spheres poured for 0.02 s)"),
    ("bench-fluid-2d.toml", "bench_fluid_2d (1 step of 3.5 M cells)"),
    ("bench-fluid-3d.toml", "bench_fluid_3d (1 step of 1.9 M cells)"),
    ("default.toml", "small_2d_scenes (3 steps)"),
    ("dkt-2d.toml", "small_2d_scenes (3 steps)"),
    ("fluidization-150.toml", "fluidization_150_on_its_bed (3 steps)"),
    ("fluidization-homogeneous.toml", "fluidization_homogeneous_on_its_bed (2 steps); tests/fluidization_study.rs runs the study at its test size"),
    ("seed-fluidization-1204.toml", "seed_fluidization_1204_runs_as_it_stands (2 steps on its shipped bed); seed_fluidization_1204_bed_is_shipped (the bed's count and geometry)"),
    ("seed-sedimentation-400.toml", "small_2d_scenes (3 steps; dlm-core/tests/sedimentation.rs runs it to t = 0.6)"),
    ("schaefer-turek-2d1.toml", "dlm-core/tests/particles_markers.rs schaefer_turek_2d1_drag_and_lift (whole run: c_D within 1 %, c_L within 5 %)"),
    ("seed-sedimentation-6400.toml", "seed_sedimentation_6400 (1 step of 3.5 M cells and 6400 disks)"),
    ("ten-cate-e1.toml", "ten_cate (2 steps each)"),
    ("ten-cate-e2.toml", "ten_cate (2 steps each)"),
    ("ten-cate-e3.toml", "ten_cate (2 steps each)"),
    ("ten-cate-e4.toml", "ten_cate (2 steps each)"),
    ("stability/cavity-re1000.toml", "stability_scenes (3 steps)"),
    ("stability/ratio-0.5.toml", "stability_scenes (3 steps)"),
    ("stability/ratio-1.001.toml", "stability_scenes (3 steps)"),
    ("stability/ratio-1.toml", "stability_scenes (3 steps)"),
    ("stability/ratio-10.toml", "stability_scenes (3 steps)"),
    ("stability/resting-bed-short-range-damped.toml", "stability_scenes (3 steps)"),
    ("stability/resting-bed-short-range.toml", "stability_scenes (3 steps)"),
    ("stability/resting-bed.toml", "stability_scenes (3 steps)"),
    ("stability/slot-60-spheres.toml", "slot_60_spheres_on_its_bed (3 steps on a 60-sphere pour to 0.12 s)"),
    ("stability/slot-one-sphere.toml", "stability_scenes (3 steps; dlm-core/tests/slot_ringing.rs checks its ringing)"),
];

/// The table above lists exactly the `.toml` files of `scenes/` and `scenes/stability/`.
#[test]
fn every_scene_is_covered() {
    let mut found = Vec::new();
    for sub in ["", "stability"] {
        let dir = root().join("scenes").join(sub);
        for e in std::fs::read_dir(&dir).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            if name.ends_with(".toml") {
                found.push(if sub.is_empty() { name } else { format!("{sub}/{name}") });
            }
        }
    }
    found.sort();
    let mut listed: Vec<String> = COVERED.iter().map(|(f, _)| f.to_string()).collect();
    listed.sort();
    assert_eq!(found, listed, "scenes/ and the table of this test differ");
}

/// The 2D scenes of `scenes/`, 3 steps each.
#[test]
fn small_2d_scenes() {
    for f in ["default.toml", "dkt-2d.toml", "seed-sedimentation-400.toml"] {
        run_steps(f, 3, &[]);
    }
}

/// The stability scenes (10⁴ steps each as shipped), 3 steps each.
#[test]
fn stability_scenes() {
    for f in [
        "cavity-re1000.toml",
        "ratio-0.5.toml",
        "ratio-1.001.toml",
        "ratio-1.toml",
        "ratio-10.toml",
        "resting-bed-short-range-damped.toml",
        "resting-bed-short-range.toml",
        "resting-bed.toml",
        "slot-one-sphere.toml",
    ] {
        run_steps(&format!("stability/{f}"), 3, &[]);
    }
}

/// The benchmark grids of the seed's runs: one step each (the grids are the point).
#[test]
fn bench_fluid_2d() {
    run_steps("bench-fluid-2d.toml", 1, &[]);
}

#[test]
fn bench_fluid_3d() {
    run_steps("bench-fluid-3d.toml", 1, &[]);
}

/// The seed's S2 as stated: 6400 disks on 3.5 M cells, one step.
#[test]
fn seed_sedimentation_6400() {
    run_steps("seed-sedimentation-6400.toml", 1, &[]);
}

/// ten Cate E1–E4 (1.6 M cells each), two steps each.
#[test]
fn ten_cate() {
    for k in 1..=4 {
        run_steps(&format!("ten-cate-e{k}.toml"), 2, &[]);
    }
}

/// The seed beds pour 1204 spheres, 320 per insertion (rate 4000/s every 0.08 s), settling for
/// seconds; reduced to the first insertion: `bed.n_particles=320`, `bed.max_time=0.02`.
const SEED_BED_REDUCED: [&str; 2] = ["bed.n_particles=320", "bed.max_time=0.02"];

/// `bed-seed-s1.toml` (Hertz–Mindlin, SI) pours its first insertion.
#[test]
fn seed_s1_bed_pours() {
    let tmp = tempfile::tempdir().unwrap();
    pour("bed-seed-s1.toml", &SEED_BED_REDUCED, tmp.path());
}

/// `seed-fluidization-1204.toml` as it stands, on the 1204-sphere bed shipped with it
/// (`scenes/data/`), 2 steps on the seed's 10 × 297 × 650 grid; and the bed file that made that
/// bed, `bed-seed-fluidization-1204.toml`, reduced to its first insertion (320 spheres).
#[test]
fn seed_fluidization_1204_runs_as_it_stands() {
    run_steps("seed-fluidization-1204.toml", 2, &[]);
    let tmp = tempfile::tempdir().unwrap();
    pour("bed-seed-fluidization-1204.toml", &SEED_BED_REDUCED, &tmp.path().join("bed"));
}

/// The bed S1 runs on is shipped with it: `seed-fluidization-1204.toml` loads (parse and
/// validation, as `dlm run` and `dlm check` do) with its `[particles.bed]` file found in
/// `scenes/data/`, 1204 spheres of the true radius 0.3175 cm, and the geometry the scene's
/// comments promise, checked here on the loaded positions: no two spheres overlap, and
/// neighbours start at least a security zone ρ = 0.06858 cm apart up to 1 % of ρ (the pour was
/// of spheres of diameter d + ρ; its contact overlaps are ~1e-5 cm); every sphere is inside the
/// box with ρ/2 to spare on the y and z walls (up to 1 % of ρ), and centred in the 0.6858 cm
/// slot within 1e-3 cm (the comment: ±1e-4 cm). Loading and the all-pairs check take well
/// under a second.
#[test]
fn seed_fluidization_1204_bed_is_shipped() {
    let scene = root().join("scenes/seed-fluidization-1204.toml");
    let p = dlm_core::scene::load(&scene, &[]).unwrap_or_else(|e| panic!("{e}"));
    let parts = p.particles.expect("S1 has particles");
    let bed = parts.bed.clone().expect("S1 takes its particles from a bed file");
    assert!(bed.is_file() && bed.starts_with(root().join("scenes/data")), "the bed file {} is not shipped in scenes/data", bed.display());
    let s = &parts.particles;
    assert_eq!(s.len(), 1204);
    let (r, rho) = (0.3175, 0.06858);
    assert!(s.iter().all(|q| q.radius == r), "every sphere has the true radius");
    let size: Vec<f64> = (0..3).map(|a| p.cells[a] as f64 * p.h).collect();
    let mut min_pair = f64::INFINITY;
    for i in 0..s.len() {
        for j in 0..i {
            let d: f64 = (0..3).map(|a| (s[i].position[a] - s[j].position[a]).powi(2)).sum::<f64>().sqrt();
            min_pair = min_pair.min(d - 2.0 * r);
        }
    }
    let wall = |a: usize| s.iter().map(|q| (q.position[a] - p.origin[a] - r).min(p.origin[a] + size[a] - q.position[a] - r)).fold(f64::INFINITY, f64::min);
    let off_centre = s.iter().map(|q| (q.position[0] - p.origin[0] - 0.5 * size[0]).abs()).fold(0.0, f64::max);
    eprintln!("S1 bed: smallest gap between spheres {min_pair:.6} cm ({:.4} ρ), to the y and z walls {:.6}, {:.6} cm, largest distance off mid-slot {off_centre:.2e} cm", min_pair / rho, wall(1), wall(2));
    assert!(min_pair > 0.99 * rho, "two spheres {min_pair} cm apart, less than the security zone {rho}");
    assert!(wall(1) > 0.99 * 0.5 * rho && wall(2) > 0.99 * 0.5 * rho, "a sphere closer than ρ/2 to a y or z wall");
    assert!(wall(0) > 0.0 && off_centre < 1e-3, "a sphere off mid-slot by {off_centre} cm");
}

/// `fluidization-150.toml` on the bed its comment names, poured by `bed-fluidization-150.toml`
/// for 0.12 s (insertions at 0, 0.05 and 0.1 s: all 150 spheres in, still falling), 3 steps.
#[test]
fn fluidization_150_on_its_bed() {
    let tmp = tempfile::tempdir().unwrap();
    let dump = pour("bed-fluidization-150.toml", &["bed.max_time=0.12"], &tmp.path().join("bed"));
    let set = format!("particles.bed.file={}", dump.display());
    run_steps("fluidization-150.toml", 3, &["--set", &set]);
}

/// `fluidization-homogeneous.toml` on the bed its comment names, poured by `bed-homogeneous.toml`
/// into the periodic box for 0.12 s (insertions at 0, 0.05 and 0.1 s: all 300 spheres in), 2 steps.
#[test]
fn fluidization_homogeneous_on_its_bed() {
    let tmp = tempfile::tempdir().unwrap();
    let dump = pour("bed-homogeneous.toml", &["bed.max_time=0.12"], &tmp.path().join("bed"));
    let set = format!("particles.bed.file={}", dump.display());
    run_steps("fluidization-homogeneous.toml", 2, &["--set", &set]);
}

/// `stability/slot-60-spheres.toml` on the 60-sphere bed of `scripts/fluidization-study --test`
/// (`bed-fluidization-150.toml` with the script's four `--set`s), poured for 0.12 s, 3 steps.
#[test]
fn slot_60_spheres_on_its_bed() {
    let tmp = tempfile::tempdir().unwrap();
    let dump = pour(
        "bed-fluidization-150.toml",
        &[
            "bed.n_particles=60",
            "bed.box_hi=[0.70378,6.858,14.4018]",
            "bed.insertion.hi=[0.70378,6.858,14.0]",
            "bed.insertion.lo=[0.0,0.0,4.0]",
            "bed.max_time=0.12",
        ],
        &tmp.path().join("bed"),
    );
    let set = format!("particles.bed.file={}", dump.display());
    run_steps("stability/slot-60-spheres.toml", 3, &["--set", &set]);
}

/// `array-sphere-0216.toml` as shipped (the whole run: 1385 steps of 16³ cells, a few CPU
/// seconds) gives what its comment promises: K = F/(6π μ a U) of the simple cubic array at
/// φ = 0.216 against Zick & Homsy's 7.442 (docs/references.md, "Stokes drag of periodic arrays",
/// secondary), with F = ρf f L³ = 1 at steady state and U the box-mean velocity of summary.json.
/// The run stops on `time.steady` (checked: it did, before its `until`). Tolerance 2.5 %: the
/// measured K is −1.6 % (the scene's comment), and the steady drag of this array spreads by
/// 2.5 % with the sphere's position in its cell (particles module doc), so a change of the
/// footprint within its known spread passes while the −6.8 % of a run stopped before steady
/// state fails.
#[test]
fn array_sphere_0216_gives_zick_and_homsy() {
    let tmp = tempfile::tempdir().unwrap();
    let s = run("array-sphere-0216.toml", &[], tmp.path());
    assert_eq!(s["steady"]["reached"].as_bool(), Some(true), "the run did not reach its steady state: {s}");
    let a = 0.3722103;
    let u = s["mean_velocity"][0].as_f64().unwrap();
    let k = 1.0 / (6.0 * std::f64::consts::PI * a * u);
    let err = k / 7.442 - 1.0;
    eprintln!("array-sphere-0216: K = {k:.4} ({:+.2} % against 7.442) at t = {} after {} steps", 100.0 * err, s["time"], s["steps"]);
    assert!(err.abs() < 0.025, "K = {k} is {:+.2} % off Zick & Homsy's 7.442", 100.0 * err);
}
