//! Checkpoints and exact restart, through the real binary:
//! * a run stopped half-way (its last checkpoint, plus a damaged newer one and a stale temporary
//!   file, as a SIGKILL in the middle of a write would leave) and resumed ends bitwise equal to
//!   the uninterrupted run, with the same history rows and frame series (nothing lost or
//!   duplicated);
//! * the same with particles: disks settling in contact with each other and the floor under
//!   Hertz–Mindlin with friction and DEM sub-steps (tangential history, lagged multiplier);
//! * Ctrl-C (SIGINT) stops at the end of a step, writes a checkpoint and exits with 130.

use dlm_core::sim::checkpoint;
use std::path::Path;
use std::process::Command;

const SCENE: &str = r#"
[grid]
box = [2.0, 1.0]
cells = [48, 24]
[fluid]
density = 1.0
viscosity = 0.01
[boundaries]
default = { type = "wall" }
x-lo = { type = "inflow", velocity = [1.0, 0.0], profile = "parabolic", ramp = 0.1 }
x-hi = { type = "outflow" }
[initial]
type = "vortex"
center = [1.0, 0.5]
radius = 0.2
speed = 1.0
[time]
dt = 0.01
until = 0.4
[output]
interval = 0.05
frames = 0.1
[checkpoint]
every_steps = 10
"#;

fn dlm(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dlm")).args(args).output().expect("dlm runs")
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "dlm failed: {}", String::from_utf8_lossy(&o.stderr));
}

fn pvd_times(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("vtk/fluid.pvd")).unwrap();
    text.lines().filter(|l| l.contains("timestep=")).map(|l| l.split('"').nth(1).unwrap().to_string()).collect()
}

#[test]
fn resumed_run_is_bitwise_identical() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let s = scene.to_str().unwrap();
    ok(&dlm(&["run", s, "--out", a.to_str().unwrap()]));
    // Stop after 20 steps (as an interruption would: the step size is not adjusted).
    ok(&dlm(&["run", s, "--out", b.to_str().unwrap(), "--steps", "20"]));
    // What a kill during a later checkpoint write could leave behind.
    let ck = b.join("checkpoints");
    let good = checkpoint::list(&ck)[0].clone();
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(ck.join("ckpt-000000000030.bin"), &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(ck.join(".ckpt-000000000040.bin.tmp"), &bytes[..100]).unwrap();
    let o = dlm(&["run", s, "--out", b.to_str().unwrap(), "--resume"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("step 20"), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, ha, sa, _) = checkpoint::newest(&a.join("checkpoints")).unwrap();
    let (_, hb, sb, _) = checkpoint::newest(&ck).unwrap();
    assert_eq!(ha.step, 40);
    assert_eq!(hb.step, 40);
    assert!(sa == sb, "final states differ (time {} vs {})", sa.time, sb.time);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for c in 0..3 {
        assert_eq!(bits(&sa.u[c]), bits(&sb.u[c]));
    }
    assert_eq!(bits(&sa.p), bits(&sb.p));
    let hist = |d: &Path| std::fs::read_to_string(d.join("history.csv")).unwrap();
    assert_eq!(hist(&a), hist(&b), "history differs");
    assert_eq!(pvd_times(&a), pvd_times(&b), "frame series differs");
    assert_eq!(pvd_times(&a).len(), 5);
}

const PARTICLE_SCENE: &str = r#"
[grid]
box = [0.6, 0.6]
cells = [48, 48]
[fluid]
density = 1.0
viscosity = 0.01
gravity = [0.0, -981.0]
[boundaries]
default = { type = "wall" }
[time]
dt = 0.001
until = 0.08
[output]
interval = 0.005
frames = 0.02
[particles]
radius = 0.05
density = 1.5
[particles.lattice]
origin = [0.2, 0.0502]
spacing = [0.1004, 0.1004]
count = [3, 2]
[collisions]
model = "hertz-mindlin"
youngs_modulus = 1e6
poisson_ratio = 0.3
restitution = 0.5
friction = 0.4
[dem]
dt = 0.0001
[checkpoint]
every_steps = 20
"#;

/// A run with particles, contacts with tangential history and DEM sub-steps, stopped at step 40
/// and resumed, ends bitwise equal to the uninterrupted run: fluid, particles, multiplier (on the
/// faces and on the markers of the default marker surface) and contact history, the particle and fluid histories and the frame series.
#[test]
fn resumed_particle_run_is_bitwise_identical() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, PARTICLE_SCENE).unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let s = scene.to_str().unwrap();
    ok(&dlm(&["run", s, "--out", a.to_str().unwrap()]));
    ok(&dlm(&["run", s, "--out", b.to_str().unwrap(), "--steps", "40"]));
    // A kill after the checkpoint, mid-way to the next one, leaves rows past it in the histories.
    let append = |f: &str, row: &str| {
        let mut t = std::fs::read_to_string(b.join(f)).unwrap();
        t.push_str(row);
        std::fs::write(b.join(f), t).unwrap();
    };
    append("history.csv", "0.045,0,0.2,0.05,0,0,0,0,0,0\n");
    append("fluid.csv", "4.500000000e-2,45,1.0e-3,0.0,0.0,0.0\n");
    let o = dlm(&["run", s, "--out", b.to_str().unwrap(), "--resume"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("step 40"), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, ha, sa, ea) = checkpoint::newest(&a.join("checkpoints")).unwrap();
    let (_, hb, sb, eb) = checkpoint::newest(&b.join("checkpoints")).unwrap();
    assert_eq!((ha.step, hb.step), (80, 80));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for c in 0..3 {
        assert_eq!(bits(&sa.u[c]), bits(&sb.u[c]), "velocity {c}");
    }
    assert_eq!(bits(&sa.p), bits(&sb.p));
    let names: Vec<_> = ea.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["particles_scalars", "particles", "particles_lagged", "particles_marker_lag", "contacts_history", "dem_history", "dem_step"]);
    for ((n, x), (_, y)) in ea.iter().zip(&eb) {
        assert_eq!(bits(x), bits(y), "array {n}");
    }
    // The run had contacts with tangential history to carry over (pair count > 0 somewhere).
    let dem = &ea.iter().find(|(n, _)| n == "dem_history").unwrap().1;
    assert!(dem.len() > 1 + 6 * 19, "no pair history in the DEM state: {dem:?}");
    for f in ["history.csv", "fluid.csv"] {
        let (x, y) = (std::fs::read_to_string(a.join(f)).unwrap(), std::fs::read_to_string(b.join(f)).unwrap());
        assert_eq!(x.lines().count(), y.lines().count(), "{f}: row count");
        assert_eq!(x, y, "{f} differs");
    }
    assert_eq!(pvd_times(&a), pvd_times(&b), "frame series differs");
}

#[test]
fn ctrl_c_checkpoints_and_exits_130() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, SCENE.replace("until = 0.4", "until = 1000.0").replace("every_steps = 10", "every_steps = 100000")).unwrap();
    let out = tmp.path().join("o");
    let mut child = Command::new(env!("CARGO_BIN_EXE_dlm"))
        .args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is stepping.
    let hist = out.join("history.csv");
    for _ in 0..300 {
        if std::fs::metadata(&hist).map(|m| m.len() > 200).unwrap_or(false) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let st = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(st.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let (_, h, _, _) = checkpoint::newest(&out.join("checkpoints")).expect("a checkpoint after Ctrl-C");
    assert!(h.step > 0);
    // The summary up to that checkpoint is there, marked incomplete.
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json beside the checkpoint");
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(s["complete"], serde_json::Value::Bool(false), "{text}");
    assert_eq!(s["time"].as_f64(), Some(h.time), "{text}");
}

/// A fixed step above the stable limit: without retries the run stops at the first step with
/// the CFL guard named and, as it writes checkpoints, names the checkpoint of its start, from
/// which a resume with a smaller step completes; with `time.retries` the too-large steps are
/// cut and retried, the run completes within the Courant limit, and summary.json lists the
/// retries.
#[test]
fn guard_stop_checkpoints_and_retries_cut_the_step() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, SCENE.replace("dt = 0.01", "dt = 0.06")).unwrap();
    let s = scene.to_str().unwrap();
    let out = tmp.path().join("stop");
    let o = dlm(&["run", s, "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("CFL exceeded at step 0") && err.contains("checkpoint"), "{err}");
    let (_, h, _, _) = checkpoint::newest(&out.join("checkpoints")).expect("the state before the failing step");
    assert_eq!(h.step, 0);
    ok(&dlm(&["run", s, "--out", out.to_str().unwrap(), "--resume", "--set", "time.dt=0.01"]));

    let out = tmp.path().join("retry");
    let o = dlm(&["run", s, "--out", out.to_str().unwrap(), "--set", "time.retries=3"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("retrying with dt"));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let d = &summary["diagnostics"];
    let retries = d["retries"].as_array().unwrap();
    assert!(!retries.is_empty());
    assert!(retries.iter().all(|r| r["reason"].as_str().unwrap().contains("CFL exceeded")), "{retries:?}");
    assert!(d["max_cfl"].as_f64().unwrap() <= 1.0, "{d}");
    assert!((summary["time"].as_f64().unwrap() - 0.4).abs() < 1e-9);
}

/// `checkpoint.keep_every_steps` keeps the checkpoints at its multiples beyond the newest two,
/// and a value that no checkpoint falls on is refused, naming the key.
#[test]
fn keep_every_steps_archives_checkpoints() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, SCENE.replace("every_steps = 10", "every_steps = 10\nkeep_every_steps = 20")).unwrap();
    let out = tmp.path().join("o");
    ok(&dlm(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let mut steps: Vec<u64> = checkpoint::list(&out.join("checkpoints"))
        .iter()
        .map(|p| checkpoint::read(p).unwrap().0.step)
        .collect();
    steps.sort();
    // 40 steps: checkpoints at 0 (the start), 10, …, 40; kept: the newest two (30, 40) and the
    // multiples of 20 (0, 20, 40).
    assert_eq!(steps, vec![0, 20, 30, 40]);

    std::fs::write(&scene, SCENE.replace("every_steps = 10", "every_steps = 10\nkeep_every_steps = 25")).unwrap();
    let o = dlm(&["check", scene.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("checkpoint.keep_every_steps") && err.contains("multiple"), "{err}");
}
