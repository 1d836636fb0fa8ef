//! Run diagnostics through the real binary: the Courant-number advice. A run whose steps sit
//! above `CFL_ADVICE` (0.5) warns on stderr and counts those steps in summary.json; the same
//! run at a step that keeps the Courant number near 0.3 does not warn. Likewise for the particle
//! Courant number |V| Δt / h of a settling disk against `PARTICLE_COURANT_ADVICE` (0.05).

use std::process::Command;

const SCENE: &str = r#"
[grid]
box = [1.0, 1.0]
cells = [32, 32]
[fluid]
density = 1.0
viscosity = 0.001
[boundaries]
default = { type = "wall" }
[initial]
type = "vortex"
center = [0.5, 0.5]
radius = 0.2
speed = 1.0
[time]
dt = DT
steps = 20
[output]
every_steps = 1
"#;

/// Runs `scene` through the binary; returns its stderr, summary.json and history.csv (the fluid's
/// rows for a fluid-only run, the particles' otherwise).
fn dlm_run(scene: &str) -> (String, serde_json::Value, String) {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    let out = tmp.path().join("o");
    let o = Command::new(env!("CARGO_BIN_EXE_dlm"))
        .args(["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{stderr}");
    let summary = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (stderr, summary, std::fs::read_to_string(out.join("history.csv")).unwrap())
}

fn run(dt: &str) -> (String, serde_json::Value, Vec<f64>) {
    let (stderr, summary, text) = dlm_run(&SCENE.replace("DT", dt));
    // The Courant number of every step, from history.csv (column `cfl`; row 0 is the start).
    let mut lines = text.lines();
    let col = lines.next().unwrap().split(',').position(|c| c == "cfl").expect("a cfl column");
    let cfl = lines.skip(1).map(|l| l.split(',').nth(col).unwrap().parse().unwrap()).collect();
    (stderr, summary, cfl)
}

#[test]
fn courant_advice_warns_and_counts() {
    // The vortex on h = 1/32: Δt = 0.012 gives Courant numbers near 0.8 (Σ|u| Δt/h), 0.0045 near 0.3.
    let (stderr, summary, cfl) = run("0.012");
    let above = cfl.iter().filter(|c| **c > 0.5).count() as u64;
    assert!(above > 0, "the run was meant to exceed 0.5: {cfl:?}");
    assert_eq!(summary["diagnostics"]["steps_above_cfl_advice"].as_u64(), Some(above), "{summary}");
    assert!(stderr.contains("warning:") && stderr.contains("Courant number above 0.5") && stderr.contains("time.cfl = 0.4"), "{stderr}");

    let (stderr, summary, cfl) = run("0.0045");
    assert!(cfl.iter().all(|c| *c <= 0.5), "{cfl:?}");
    assert_eq!(summary["diagnostics"]["steps_above_cfl_advice"].as_u64(), Some(0));
    assert!(!stderr.contains("warning:"), "{stderr}");
}

const DISK: &str = r#"
[grid]
box = [1.0, 2.0]
cells = [32, 64]
[fluid]
density = 1.0
viscosity = 0.01
gravity = [0.0, -9.81]
[boundaries]
default = { type = "wall" }
[time]
dt = DT
steps = 20
[output]
every_steps = 1
[particles]
radius = 0.1
density = 2.0
kind = "free"
boundary = "volume-fraction"    # the warning is the volume fraction's (its step error grows with |V| dt / h)
[[particles.list]]
position = [0.5, 1.5]
"#;

/// Runs the settling disk; returns stderr, summary.json, and |V| Δt / h of every step from
/// history.csv (columns `vx`, `vy`; the row at t = 0 is skipped).
fn run_disk(dt: &str) -> (String, serde_json::Value, Vec<f64>) {
    let (stderr, summary, text) = dlm_run(&DISK.replace("DT", dt));
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|c| *c == n).unwrap_or_else(|| panic!("no {n} column in {head:?}"));
    let (vx, vy) = (col("vx"), col("vy"));
    let (dt, h) = (dt.parse::<f64>().unwrap(), 1.0 / 32.0);
    let moved = lines
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            f[vx].hypot(f[vy]) * dt / h
        })
        .collect();
    (stderr, summary, moved)
}

#[test]
fn particle_courant_is_reported_and_advised() {
    // A disk of twice the fluid's density, released from rest: after 20 steps of 0.01 it moves
    // ~0.1 cells per step, after 20 steps of 0.001 ~0.003.
    let (stderr, summary, moved) = run_disk("0.01");
    assert_eq!(moved.len(), 20, "one history row per step");
    let largest = moved.iter().cloned().fold(0.0, f64::max);
    assert!(largest > 0.05, "the run was meant to exceed 0.05 cells per step: {moved:?}");
    let reported = summary["diagnostics"]["max_particle_courant"].as_f64().expect("max_particle_courant in summary.json");
    // history.csv prints the shortest round-trip digits: the two agree to round-off.
    assert!((reported - largest).abs() <= 1e-12 * largest, "summary {reported} against history {largest}");
    assert!(stderr.contains("warning:") && stderr.contains("cells per step") && stderr.contains("max_particle_courant"), "{stderr}");

    let (stderr, summary, moved) = run_disk("0.001");
    let largest = moved.iter().cloned().fold(0.0, f64::max);
    assert!(largest < 0.05, "{moved:?}");
    let reported = summary["diagnostics"]["max_particle_courant"].as_f64().unwrap();
    assert!((reported - largest).abs() <= 1e-12 * largest, "summary {reported} against history {largest}");
    assert!(!stderr.contains("warning:"), "{stderr}");
}
