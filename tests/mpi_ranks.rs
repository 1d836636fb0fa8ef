//! `dlm run` on several MPI ranks (cargo feature `mpi`, issue 22), through the real binary and
//! Open MPI's `mpirun --oversubscribe --allow-run-as-root -n N`:
//! * fluid-only scenes on 1, 2, 3 and 4 ranks give the one-process run's results **bitwise**:
//!   history.csv byte for byte, summary.json's steps, time and diagnostics, and the final
//!   ParaView frame byte for byte (2D with transform and relaxation viscous solves and solve
//!   verification; 3D with inflow and outflow, transform and relaxation viscous solves).
//!   Tolerance 0: each rank steps its slab of planes with halos from its neighbours, every
//!   value is computed by the serial operations from the serial inputs, and the sums of the
//!   history are added in the serial order (docs/mpi.md);
//! * more ranks than cells along the slab axis is refused, naming the counts, exit 1;
//! * a scene with particles on 2 ranks is refused (not supported yet); on 1 rank under mpirun
//!   it runs exactly as without mpirun;
//! * a guard that trips stops every rank with a message naming the rank, and no hang;
//! * commands other than `run` and `bench` are refused on several ranks.
#![cfg(feature = "mpi")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const DLM: &str = env!("CARGO_BIN_EXE_dlm");

/// A vortex in a channel with a parabolic inflow and an outflow, 30 steps, frames every 15.
const CHANNEL_2D: &str = r#"
[grid]
box = [2.0, 1.0]
cells = [40, 20]
[fluid]
density = 1.0
viscosity = 0.01
[boundaries]
default = { type = "wall" }
x-lo = { type = "inflow", velocity = [1.0, 0.0], profile = "parabolic" }
x-hi = { type = "outflow" }
[initial]
type = "vortex"
center = [1.0, 0.5]
radius = 0.2
speed = 1.0
[time]
dt = 0.008
steps = 30
[output]
every_steps = 2
frames = 0.12
"#;

/// A 3D box with inflow at the bottom and outflow at the top, walls around, 10 steps.
const COLUMN_3D: &str = r#"
[grid]
box = [0.6, 0.5, 1.0]
cells = [12, 10, 20]
[fluid]
density = 1.0
viscosity = 0.01
[boundaries]
default = { type = "wall" }
z-lo = { type = "inflow", velocity = [0.0, 0.0, 1.0], ramp = 0.02 }
z-hi = { type = "outflow" }
[time]
dt = 0.005
steps = 10
[output]
every_steps = 1
frames = 0.05
[solver]
viscous = "transform"
"#;

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary folder")
}

fn write_scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Run `cmd`, killing it after two minutes (a hang fails the test instead of stalling it).
fn run_bounded(mut cmd: Command) -> Output {
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("start the command");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > Duration::from_secs(120) {
            child.kill().ok();
            let out = child.wait_with_output().expect("output");
            panic!("no exit after 120 s (hang?); stderr:\n{}", String::from_utf8_lossy(&out.stderr));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// `dlm run SCENE --out OUT ARGS` on one process, without MPI.
fn serial(scene: &Path, out: &Path, args: &[&str]) -> Output {
    let mut c = Command::new(DLM);
    c.arg("run").arg(scene).arg("--out").arg(out).arg("--threads").arg("1").args(args);
    run_bounded(c)
}

/// The same on `n` MPI ranks.
fn on_ranks(n: usize, scene: &Path, out: &Path, args: &[&str]) -> Output {
    let mut c = Command::new("mpirun");
    c.args(["--oversubscribe", "--allow-run-as-root", "-n", &n.to_string(), DLM, "run"])
        .arg(scene)
        .arg("--out")
        .arg(out)
        .args(["--threads", "1"])
        .args(args);
    run_bounded(c)
}

fn ok(o: &Output, what: &str) {
    assert!(o.status.success(), "{what} failed ({}):\n{}", o.status, String::from_utf8_lossy(&o.stderr));
}

/// summary.json without the wall-clock parts (times and thread counts differ between runs).
fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    serde_json::json!({ "steps": v["steps"], "time": v["time"], "diagnostics": v["diagnostics"], "complete": v["complete"] })
}

/// The newest frame of the fluid series (`vtk/fluid/fluid_NNNNNN.vti`).
fn last_frame(out: &Path) -> PathBuf {
    let mut frames: Vec<PathBuf> = std::fs::read_dir(out.join("vtk").join("fluid"))
        .expect("vtk folder")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "vti"))
        .collect();
    frames.sort();
    frames.pop().expect("a .vti frame")
}

/// Law: the run on `n` ranks gives the serial run's history, summary and last frame bitwise.
fn assert_same(serial_out: &Path, out: &Path, n: usize) {
    let a = std::fs::read_to_string(serial_out.join("history.csv")).unwrap();
    let b = std::fs::read_to_string(out.join("history.csv")).unwrap();
    assert_eq!(a, b, "history.csv on {n} ranks differs from the serial run");
    assert_eq!(summary(serial_out), summary(out), "summary.json on {n} ranks differs");
    let (fa, fb) = (last_frame(serial_out), last_frame(out));
    assert_eq!(fa.file_name(), fb.file_name());
    assert!(std::fs::read(&fa).unwrap() == std::fs::read(&fb).unwrap(), "{} on {n} ranks differs", fb.display());
}

/// A 3D box with a short x (the bench-fluid-3d shape: x–y planes in the solves), inflow at the
/// bottom, outflow at the top, relaxation viscous solves, 6 steps.
const SLOT_3D: &str = r#"
[grid]
box = [0.4, 2.0, 2.4]
cells = [4, 20, 24]
[fluid]
density = 1.0
viscosity = 0.01
[boundaries]
default = { type = "wall" }
z-lo = { type = "inflow", velocity = [0.0, 0.0, 1.0], ramp = 0.02 }
z-hi = { type = "outflow" }
[time]
dt = 0.01
steps = 6
[output]
every_steps = 1
frames = 0.03
[solver]
viscous = "relaxation"
"#;

fn check_ranks(scene_text: &str, extra: &[&str]) {
    let d = tmp();
    let scene = write_scene(d.path(), "scene.toml", scene_text);
    let reference = d.path().join("serial");
    ok(&serial(&scene, &reference, extra), "serial run");
    for n in 1..=4 {
        let out = d.path().join(format!("ranks{n}"));
        let o = on_ranks(n, &scene, &out, extra);
        ok(&o, &format!("run on {n} ranks"));
        if n > 1 {
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(err.contains(&format!("running on {n} ranks: the stencils and the transform solves split")), "{err}");
        }
        assert_same(&reference, &out, n);
    }
}

/// 2D channel, viscous solves by transform (distributed) and with every solve verified.
#[test]
fn channel_2d_transform_is_bitwise_serial() {
    check_ranks(CHANNEL_2D, &["--set", "solver.viscous=\"transform\"", "--set", "solver.verify=true"]);
}

/// 2D channel with the default viscous choice (relaxation at this νΔt/h²: done by every rank).
#[test]
fn channel_2d_auto_is_bitwise_serial() {
    check_ranks(CHANNEL_2D, &[]);
}

/// 3D column with inflow and outflow.
#[test]
fn column_3d_is_bitwise_serial() {
    check_ranks(COLUMN_3D, &[]);
}

/// 3D slot (short x, x–y planes in the solves) with relaxation viscous solves split too.
#[test]
fn slot_3d_relaxation_is_bitwise_serial() {
    check_ranks(SLOT_3D, &[]);
}

/// Law: more ranks than cells along the slab axis (y in 2D) is refused, naming both counts.
#[test]
fn too_many_ranks_is_refused() {
    let d = tmp();
    let scene = write_scene(d.path(), "thin.toml", &CHANNEL_2D.replace("cells = [40, 20]", "cells = [40, 3]").replace("box = [2.0, 1.0]", "box = [2.0, 0.15]"));
    let o = on_ranks(4, &scene, &d.path().join("out"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "4 ranks on 3 cells ran");
    assert!(err.contains("4 ranks") && err.contains("only 3 cells along y"), "{err}");
}

/// Law: particles on several ranks are refused with a message saying so; on one rank under
/// mpirun the run is the serial run (history bitwise).
#[test]
fn particles_need_one_rank() {
    let d = tmp();
    let text = format!(
        "{}\n[particles]\nradius = 0.1\ndensity = 1.5\nkind = \"free\"\n[[particles.list]]\nposition = [1.4, 0.5]\n",
        CHANNEL_2D.replace("steps = 30", "steps = 6")
    );
    let text = text.replace("[fluid]\ndensity = 1.0", "[fluid]\ngravity = [0.0, -1.0]\ndensity = 1.0");
    let scene = write_scene(d.path(), "particle.toml", &text);
    let o = on_ranks(2, &scene, &d.path().join("two"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "particles ran on 2 ranks");
    assert!(err.contains("particles on several ranks are not supported yet"), "{err}");
    assert!(err.contains("rank"), "{err}");
    let reference = d.path().join("serial");
    ok(&serial(&scene, &reference, &[]), "serial run with a particle");
    let one = d.path().join("one");
    ok(&on_ranks(1, &scene, &one, &[]), "one rank with a particle");
    for f in ["history.csv", "fluid.csv"] {
        assert_eq!(std::fs::read_to_string(reference.join(f)).unwrap(), std::fs::read_to_string(one.join(f)).unwrap(), "{f}");
    }
}

/// Law: a guard (here the CFL limit) stops all ranks, naming the rank, with a non-zero exit.
#[test]
fn a_guard_stops_every_rank() {
    let d = tmp();
    let scene = write_scene(d.path(), "fast.toml", &CHANNEL_2D.replace("dt = 0.008", "dt = 0.2"));
    let o = on_ranks(2, &scene, &d.path().join("out"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "the run passed its guard");
    assert!(err.contains("error on rank") && err.contains("stopping all 2 ranks"), "{err}");
}

/// Law: commands other than `run` and `bench` are refused on several ranks (N copies would write
/// the same files), naming the rank count.
#[test]
fn other_commands_need_one_rank() {
    let d = tmp();
    let scene = write_scene(d.path(), "scene.toml", CHANNEL_2D);
    let mut c = Command::new("mpirun");
    c.args(["--oversubscribe", "--allow-run-as-root", "-n", "2", DLM, "check"]).arg(&scene);
    let o = run_bounded(c);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "dlm check ran on 2 ranks");
    assert!(err.contains("only `dlm run` and `dlm bench` run on several MPI ranks") && err.contains("2 ranks"), "{err}");
}
