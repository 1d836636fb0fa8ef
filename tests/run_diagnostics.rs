//! Run diagnostics through the real binary: the Courant-number advice. A run whose steps sit
//! above `CFL_ADVICE` (0.5) warns on stderr and counts those steps in summary.json; the same
//! run at a step that keeps the Courant number near 0.3 does not warn.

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

fn run(dt: &str) -> (String, serde_json::Value, Vec<f64>) {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, SCENE.replace("DT", dt)).unwrap();
    let out = tmp.path().join("o");
    let o = Command::new(env!("CARGO_BIN_EXE_dlm"))
        .args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{stderr}");
    let summary = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // The Courant number of every step, from history.csv (column `cfl`; row 0 is the start).
    let text = std::fs::read_to_string(out.join("history.csv")).unwrap();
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
