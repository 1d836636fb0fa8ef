//! The reduced fluidization comparison end to end (issue 8): `scripts/fluidization-study --test`
//! pours a 60-sphere bed (the seed's S1 spheres and slot, docs/references.md S1) with `dlm bed`, runs
//! it by `dlm run` (resolved) and by the real DPMFoam v1912 (`dlm foam-case` + Allrun) at no
//! inflow and at a superficial velocity of 5 cm/s (3.5 × the Wen–Yu U_mf = 1.43 cm/s), 1.2 s
//! each, and tabulates the bed. About 2.5 CPU minutes (35 CPU s per simulated second for each
//! code).
//!
//! Physical assertions (time averages over the last 40 % of each run, sweep.csv):
//! * the resolved bed rests at no inflow: its mean particle height moves by less than 2 % of a
//!   diameter over the window, and its mean particle speed stays below 0.5 × U_mf (Wen–Yu), far
//!   below the fluidized bed's (3.3 cm/s at 5 cm/s). It is not zero: the seed's stiff repulsion
//!   with DEM sub-steps leaves a 0.3–0.6 cm/s jitter (docs/fluidization-study.md);
//! * DPMFoam's bed (its liquid set-up, `ddt(alpha.water) steadyState`) is at rest at no inflow:
//!   mean speed below 0.1 cm/s — without that line the same bed reaches metres per second
//!   (docs/peers.md Addendum; docs/fluidization-study.md);
//! * at 5 cm/s the pressure drop across the bed carries its buoyant weight within 10 % in both
//!   codes once the shear of the side walls on the fluid is taken off (the column's momentum
//!   balance Δp A = W + F_wall; in the 1.08 d slot the walls take 9 % in the resolved run):
//!   |(Δp − F_wall/A) A / (N V (ρs − ρf) g) − 1| < 0.1; the raw Δp within 20 %; and both beds
//!   have risen (mean particle height above the resting bed's).

use std::collections::HashMap;
use std::process::Command;

fn sweep(csv: &str) -> HashMap<(String, String), HashMap<String, f64>> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut out = HashMap::new();
    for l in lines {
        let c: Vec<&str> = l.split(',').collect();
        let row: HashMap<String, f64> = head.iter().zip(&c).filter_map(|(k, v)| v.parse().ok().map(|x| (k.to_string(), x))).collect();
        out.insert((c[0].to_string(), c[1].to_string()), row);
    }
    out
}

/// The peer programs and Python the study scripts need, with the package that provides each.
fn require_peers() {
    for (prog, pkg) in [("DPMFoam", "openfoam"), ("blockMesh", "openfoam")] {
        assert!(
            Command::new(prog).arg("-help").env("WM_PROJECT_DIR", "/usr/share/openfoam").output().is_ok(),
            "{prog} not found: apt-get install {pkg} (scripts/test does)"
        );
    }
    let numpy = Command::new("/usr/bin/python3").args(["-c", "import numpy"]).status();
    assert!(numpy.is_ok_and(|s| s.success()), "/usr/bin/python3 with numpy needed: apt-get install python3-numpy (scripts/test does)");
}

/// Run `scripts/NAME ARGS` with this build's dlm; fails the test, with its output, unless it
/// succeeds.
fn run_script(name: &str, args: &[&str]) {
    let o = Command::new("/usr/bin/python3")
        .arg(format!("{}/scripts/{name}", env!("CARGO_MANIFEST_DIR")))
        .args(args)
        .env("DLM", env!("CARGO_BIN_EXE_dlm"))
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    println!("{stdout}");
    assert!(o.status.success(), "scripts/{name} failed:\n{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn reduced_fluidization_rests_and_carries_its_weight_in_both_codes() {
    require_peers();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("study");
    run_script("fluidization-study", &["--test", "--no-plots", "--out", out.to_str().unwrap(), "--threads", "2"]);
    let s = sweep(&std::fs::read_to_string(out.join("sweep.csv")).unwrap());
    let get = |code: &str, u: &str, k: &str| s[&(code.to_string(), u.to_string())][k];
    let (d, umf) = (0.635, 1.43);
    let drift = get("ours", "0", "mean_z_drift");
    assert!(drift.abs() < 0.02 * d, "resolved bed at no inflow: mean height moved {drift} cm");
    let v = get("ours", "0", "mean_speed");
    assert!(v < 0.5 * umf, "resolved bed at no inflow: mean speed {v} cm/s");
    let v = get("dpm", "0", "mean_speed");
    assert!(v < 0.1, "DPMFoam bed at no inflow: mean speed {v} cm/s");
    for code in ["ours", "dpm"] {
        let r = get(code, "5", "dp_minus_wall_over_w");
        assert!((r - 1.0).abs() < 0.1, "{code} at 5 cm/s: (pressure drop − wall shear) / buoyant weight = {r}");
        let r = get(code, "5", "dp_over_w");
        assert!((r - 1.0).abs() < 0.2, "{code} at 5 cm/s: pressure drop / buoyant weight = {r}");
        let (z, z0) = (get(code, "5", "mean_z"), get(code, "0", "mean_z"));
        assert!(z > z0 + 0.5, "{code} at 5 cm/s: mean particle height {z} cm not above the resting {z0} cm");
    }
}

/// `dlm foam-case` converts a cgs scene to the SI case: box, cells (≥ 3 d, at least one),
/// the particles' own positions (cm → m), the superficial inflow of the z-lo face, the fluid (a
/// liquid gets `ddt(alpha.water) steadyState`; `--ddt euler` writes v1912's default), and refuses
/// bad scenes naming the key.
#[test]
fn foam_case_writes_the_scene_in_si_and_refuses_bad_scenes() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("s.toml");
    let text = r#"
[grid]
box = [0.6858, 6.858, 12.3444]
h = 0.13716
[fluid]
density = 1.0
viscosity = 0.01
gravity = [0.0, 0.0, -981.0]
[boundaries]
default = { type = "wall" }
z-lo = { type = "inflow", velocity = [0.0, 0.0, 2.5], ramp = 0.02 }
z-hi = { type = "outflow" }
[time]
dt = 1e-3
until = 0.5
[particles]
radius = 0.3175
density = 1.14
[[particles.list]]
position = [0.3429, 1.0, 1.0]
[[particles.list]]
position = [0.3429, 3.0, 2.5]
"#;
    std::fs::write(&scene, text).unwrap();
    let dir = tmp.path().join("case");
    let dlm = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_dlm")).args(args).output().unwrap();
    let o = dlm(&["foam-case", scene.to_str().unwrap(), dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let pos = read("constant/kinematicCloudPositions");
    assert!(pos.contains("(0.003429 0.01 0.01)") && pos.contains("(0.003429 0.03 0.025)"), "{pos}");
    // 0.123444 m / (3 × 6.35 mm) = 6.5 → 6 cells; 0.06858 / 0.01905 → 3; the slot: 1.
    assert!(read("system/blockMeshDict").contains("(1 3 6)"));
    assert!(read("0/U.water").contains("inletVelocity uniform (0 0 0.025)"));
    assert!(read("constant/transportProperties").contains("nu 1e-6;"));
    assert!(read("constant/kinematicCloudProperties").contains("rho0 1140"));
    assert!(read("system/controlDict").contains("endTime 0.5;"));
    assert!(read("system/fvSchemes").contains("ddt(alpha.water) steadyState"));
    assert!(read("README").contains("1 - exp(-t/0.02)"));
    let o = dlm(&["foam-case", scene.to_str().unwrap(), dir.to_str().unwrap(), "--ddt", "euler"]);
    assert!(o.status.success());
    assert!(!read("system/fvSchemes").contains("steadyState"));
    // Periodic sides become cyclic patch pairs (each field wraps there), and --drag picks the law.
    let per = tmp.path().join("periodic.toml");
    let sides = "default = { type = \"wall\" }\nx-lo = { type = \"periodic\" }\nx-hi = { type = \"periodic\" }\ny-lo = { type = \"periodic\" }\ny-hi = { type = \"periodic\" }";
    std::fs::write(&per, text.replace("default = { type = \"wall\" }", sides)).unwrap();
    let o = dlm(&["foam-case", per.to_str().unwrap(), dir.to_str().unwrap(), "--drag", "wen-yu"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mesh = read("system/blockMeshDict");
    assert!(mesh.contains("xlo { type cyclic; neighbourPatch xhi;") && mesh.contains("yhi { type cyclic; neighbourPatch ylo;") && !mesh.contains("walls"), "{mesh}");
    for f in ["0/U.water", "0/p"] {
        assert!(read(f).contains("\"(xlo|xhi|ylo|yhi)\" { type cyclic; }") && !read(f).contains("walls"), "{f}");
    }
    let cloud = read("constant/kinematicCloudProperties");
    assert!(cloud.contains("WenYuDrag        { alphac alpha.water; }") && !cloud.contains("ErgunWenYuDrag"), "{cloud}");
    assert!(read("README").contains("Sides: x cyclic, y cyclic; drag law WenYuDrag."));
    // Bad scenes.
    for (from, to, key) in [
        ("default = { type = \"wall\" }", "default = { type = \"wall\" }\ny-lo = { type = \"outflow\" }", "boundaries.y-lo"),
        ("velocity = [0.0, 0.0, 2.5]", "velocity = [0.5, 0.0, 2.5]", "boundaries.z-lo"),
        ("[[particles.list]]\nposition = [0.3429, 1.0, 1.0]\n", "[[particles.list]]\nposition = [0.3429, 1.0, 1.0]\nradius = 0.2\n", "particles.list[1]"),
    ] {
        assert!(text.contains(from), "{from}");
        let bad = tmp.path().join("bad.toml");
        std::fs::write(&bad, text.replace(from, to)).unwrap();
        let o = dlm(&["foam-case", bad.to_str().unwrap(), tmp.path().join("bad").to_str().unwrap()]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(key), "{key}: {e}");
    }
    let flat = tmp.path().join("flat.toml");
    std::fs::write(&flat, "[grid]\nbox = [1.0, 2.0]\ncells = [8, 16]\n[fluid]\ndensity = 1.0\nviscosity = 0.01\n[time]\ndt = 1e-3\nuntil = 0.1\n").unwrap();
    let o = dlm(&["foam-case", flat.to_str().unwrap(), tmp.path().join("bad").to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("grid.box") && e.contains("3D"), "{e}");
    let o = dlm(&["foam-case", scene.to_str().unwrap(), dir.to_str().unwrap(), "--cells", "1,6,6"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("gotcha 6"), "{e}");
}

/// The comparative study in one command at its smoke-test size (`scripts/comparative-study
/// --test`, issue 21): a tiny Stokes drag array (`dlm drag-arrays`), then the homogeneous bed
/// (`scripts/fluidization-study --geometry homogeneous --test`, docs/fluidization-homogeneous.md):
/// 80 of the seed's spheres poured by `dlm bed` into a 6 d × 6 d box periodic in x and y, run by
/// `dlm run` at d = 4 h (0.6 s) and by the real DPMFoam v1912 with cyclic sides and two of its
/// drag laws (ErgunWenYu, sphereDrag; 0.3 s), at no inflow and at 4 cm/s (2.8 × the Wen–Yu
/// U_mf = 1.43 cm/s), plus one sphere settling alone in the same cross-section; then the report.
/// Physical assertions (time averages over the last 40 % of each run):
/// * every bed rests at no inflow: mean particle speed below 0.5 U_mf (resolved; the DEM
///   sub-steps leave a jitter) and below 0.1 cm/s (DPMFoam);
/// * with no side walls a fluidized bed's weight is carried by the fluid alone: at 4 cm/s the
///   resolved pressure drop over the buoyant weight per area is 1 within 10 %, and the resolved
///   bed has expanded (2⟨z⟩ at least 10 % above the resting bed's);
/// * the lone sphere settles at a plateau below the unbounded terminal velocity of the
///   correlation (its periodic images hinder it) and above half of it;
/// * every run carries a steadiness verdict, and both correlations' voidage curves are written;
/// * report.md has the drag table and the bed's sections, and ranks the DPMFoam laws.
#[test]
fn comparative_study_runs_end_to_end() {
    require_peers();
    let tmp = tempfile::tempdir().unwrap();
    let top = tmp.path().join("study");
    let out = top.join("bed");
    run_script("comparative-study", &["--test", "--out", top.to_str().unwrap(), "--threads", "2"]);
    let s = sweep(&std::fs::read_to_string(out.join("sweep.csv")).unwrap());
    let get = |code: &str, u: &str, k: &str| s[&(code.to_string(), u.to_string())][k];
    let umf = 1.43;
    assert!(get("ours", "0", "mean_speed") < 0.5 * umf, "resolved bed at no inflow: mean speed {} cm/s", get("ours", "0", "mean_speed"));
    for code in ["dpm", "dpm-sphere"] {
        let v = get(code, "0", "mean_speed");
        assert!(v < 0.1, "{code} bed at no inflow: mean speed {v} cm/s");
    }
    let r = get("ours", "4", "dp_over_w");
    assert!((r - 1.0).abs() < 0.1, "resolved at 4 cm/s: pressure drop / buoyant weight = {r}");
    let (h, h0) = (get("ours", "4", "bed_height"), get("ours", "0", "bed_height"));
    assert!(h > 1.1 * h0, "resolved at 4 cm/s: bed height {h} cm, at rest {h0} cm");
    for code in ["ours", "dpm", "dpm-sphere"] {
        for u in ["0", "4"] {
            let v = get(code, u, "steady");
            assert!(v == 0.0 || v == 1.0, "{code} at {u} cm/s: steady = {v}");
        }
    }
    let voidage = std::fs::read_to_string(out.join("voidage.csv")).unwrap();
    for code in ["richardson-zaki", "garside-al-dibouni"] {
        let e: Vec<f64> = voidage.lines().filter(|l| l.starts_with(&format!("{code},"))).map(|l| l.rsplit(',').next().unwrap().parse().unwrap()).collect();
        assert!(e.len() >= 2 && e.iter().all(|e| *e > 0.3 && *e < 1.0), "{code}: voidage curve {e:?}");
    }
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let single = &summary["single_sphere"];
    let (ut, rows) = (single["u_t"].as_f64().unwrap(), single["rows"].as_u64().unwrap());
    let ut_corr = summary["fits"][0]["u_t_correlation"].as_f64().unwrap();
    assert!(rows >= 3, "the lone sphere did not reach a plateau: {single}");
    assert!(ut < ut_corr && ut > 0.5 * ut_corr, "the lone sphere settles at {ut} cm/s; unbounded (correlation) {ut_corr} cm/s");
    let report = std::fs::read_to_string(top.join("report.md")).unwrap();
    for part in ["## 1. Drag of fixed random arrays", "| 0.2000 | 0 |", "## 2. A homogeneous bed", "Closest DPMFoam drag law", "png/drag-vs-phi-stokes.png"] {
        assert!(report.contains(part), "report.md lacks {part:?}:\n{report}");
    }
    assert!(top.join("png/drag-vs-phi-stokes.png").is_file() && top.join("png/bed-voidage-vs-u.png").is_file());
}
