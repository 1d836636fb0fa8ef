//! `dlm drag-arrays` through the real binary: a tiny Stokes random array against van der Hoef,
//! Beetstra & Kuipers (2005); a bed poured by `dlm bed` as input; bad arguments refused with a
//! message naming the option and the range.

use std::path::Path;
use std::process::Command;

fn dlm(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dlm")).args(args).output().expect("dlm runs")
}

fn ok(args: &[&str]) -> std::process::Output {
    let o = dlm(args);
    assert!(o.status.success(), "dlm {args:?} failed: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// The CSV's rows as column name → value maps.
fn rows(csv: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines.map(|l| header.iter().cloned().zip(l.split(',').map(String::from)).collect()).collect()
}

fn num(row: &std::collections::BTreeMap<String, String>, key: &str) -> f64 {
    row[key].parse().unwrap_or_else(|_| panic!("{key} = {} is not a number", row[key]))
}

/// van der Hoef et al. (2005)'s fit at φ = 0.2: 10·0.2/0.64 + 0.64(1 + 1.5√0.2) = 4.194325.
const VDH_02: f64 = 4.194325;

/// Eight fixed random spheres at φ = 0.2 (seed 1), 8 cells per diameter, Stokes flow, one
/// realisation, run to the steady criterion (time.steady = 1e-4): the normalised drag
/// F_d/(3πμdU_s) against van der Hoef et al.'s random-array fit 4.194.
///
/// Measured with the default marker surface: F = 3.9814, −5.08 % against 4.194. Measured
/// (2026-12-22, dev profile, 2 threads, the volume-fraction surface, then the default): F = 4.0216,
/// −4.1 % against 4.194, steady after 1230 steps (t = 38.6 d²/ν), about 13 s.
/// Tolerance 8 %, twice the measured gap, which has two parts this size cannot separate: the
/// resolution (d = 8 h, where the footprint's retraction, calibrated at 16 h, and the
/// sub-cell positions of 8 spheres leave a few percent: docs/accuracy.md) and the one small
/// realisation (an 8-sphere box against van der Hoef et al.'s ensemble fit). A wrong (1 − φ)
/// convention (−20 % or +25 % at φ = 0.2) or a wrong body force fails it, and the run must
/// meet its steady criterion (the drag approaches from below: −7.9 % at t = 6 d²/ν).
#[test]
fn stokes_random_array_near_van_der_hoef() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("drag");
    let o = ok(&[
        "drag-arrays",
        "--phi",
        "0.2",
        "--spheres",
        "8",
        "--resolution",
        "8",
        "--re",
        "0",
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    eprintln!("{}", String::from_utf8_lossy(&o.stderr));
    let r = rows(&out.join("drag-arrays.csv"));
    assert_eq!(r.len(), 1);
    let row = &r[0];
    assert_eq!(row["steady"], "true", "{row:?}");
    assert!((num(row, "phi") - 0.2).abs() < 1e-9);
    assert!(num(row, "re") < 2e-3, "Stokes flow: Re = {}", num(row, "re"));
    assert!(num(row, "accel_ratio").abs() < 1e-3, "{row:?}");
    let f = num(row, "drag");
    assert!((num(row, "vdh2005") - VDH_02).abs() < 1e-5);
    let err = f / VDH_02 - 1.0;
    eprintln!("drag-arrays phi 0.2, 8 spheres, 8 cells/d: F = {f:.4} ({:+.2} % against van der Hoef 2005)", 100.0 * err);
    assert!(err.abs() < 0.08, "F = {f} is {:+.2} % off van der Hoef's {VDH_02}", 100.0 * err);
    let md = std::fs::read_to_string(out.join("drag-arrays.md")).unwrap();
    assert!(md.contains("vdh2005") && md.contains("| 0.2000 |"), "{md}");
    // The run's scene is kept and is a `dlm run` scene.
    let scene = out.join("runs/phi0.2-s1-re0-r8/scene.toml");
    ok(&["check", scene.to_str().unwrap()]);
}

/// Beds poured by `dlm bed` with the built-in DEM and with the real LIGGGHTS (`--engine
/// liggghts`; 20 glass spheres, d = 1 cm, SI units, between walls) are taken as two
/// realisations: each periodic box is its bed's box cut at the top of the spheres and widened to
/// whole cells (3 d = 12 cells across at 4 cells per diameter), its solid fraction N π/6 / V is
/// the CSV's, and a short run (capped at 0.05 d²/ν) writes its row with a positive drag.
#[test]
fn poured_beds_as_input() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(
        d.join("bed.toml"),
        r#"
[bed]
n_particles = 20
diameter = 0.01
density = 2500.0
box_lo = [0.0, 0.0, 0.0]
box_hi = [0.03, 0.03, 0.08]
gravity = [0.0, 0.0, -9.81]
dt = 2e-5
ke_threshold = 1e-8
max_time = 1.0
seed = 3
[bed.insertion]
lo = [0.0, 0.0, 0.01]
hi = [0.03, 0.03, 0.08]
[bed.collisions]
model = "hertz-mindlin"
youngs_modulus = 1e7
poisson_ratio = 0.3
restitution = 0.3
friction = 0.3
"#,
    )
    .unwrap();
    let bed = d.join("bed.toml");
    ok(&["bed", bed.to_str().unwrap(), "--out", d.join("builtin").to_str().unwrap()]);
    ok(&["bed", bed.to_str().unwrap(), "--engine", "liggghts", "--out", d.join("liggghts").to_str().unwrap()]);
    let beds = format!("{},{}", d.join("builtin/bed.dump").display(), d.join("liggghts/bed.dump").display());
    let out = d.join("drag");
    ok(&["drag-arrays", "--bed", &beds, "--resolution", "4", "--max-time", "0.05", "--out", out.to_str().unwrap(), "--threads", "2"]);
    let r = rows(&out.join("drag-arrays.csv"));
    assert_eq!(r.len(), 2);
    for row in &r {
        let cells = [num(row, "cells_x"), num(row, "cells_y"), num(row, "cells_z")];
        let volume: f64 = cells.iter().map(|c| c / 4.0).product();
        let phi = 20.0 * std::f64::consts::PI / 6.0 / volume;
        assert!((num(row, "phi") - phi).abs() < 1e-5, "phi {} against {phi}", num(row, "phi"));
        assert_eq!((cells[0], cells[1]), (12.0, 12.0));
        assert!((0.3..0.7).contains(&phi), "a packed bed: phi = {phi}");
        assert!(num(row, "drag").is_finite() && num(row, "drag") > 0.0, "{row:?}");
    }
}

/// Bad arguments: non-zero exit, `error:` naming the option and what it expects, no panic.
#[test]
fn bad_arguments_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let o = out.to_str().unwrap();
    let missing = tmp.path().join("missing.dump");
    let bad_dump = tmp.path().join("bad.dump");
    std::fs::write(&bad_dump, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z radius\n1 0.5 0.5 zero 0.5\n").unwrap();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["--phi", "0.6"], vec!["--phi", "0.6", "(0, 0.45]"]),
        (vec!["--phi", "0.2,0"], vec!["--phi", "(0, 0.45]"]),
        (vec!["--resolution", "2"], vec!["--resolution", "[4, 64]"]),
        (vec!["--re=-1"], vec!["--re", "[0, 1000]"]),
        (vec!["--re", "nan"], vec!["--re"]),
        (vec!["--steady", "0"], vec!["--steady", "(0, 0.1]"]),
        (vec!["--max-time=-1"], vec!["--max-time", "(0, 10000]"]),
        (vec!["--spheres", "0"], vec!["--spheres"]),
        (vec!["--realisations", "0"], vec!["--realisations"]),
        (vec!["--bed", missing.to_str().unwrap()], vec!["--bed", "missing.dump", "no such file"]),
        (vec!["--bed", bad_dump.to_str().unwrap()], vec!["--bed", "bad.dump:10", "column z"]),
        (vec!["--bed", bad_dump.to_str().unwrap(), "--phi", "0.2"], vec!["--phi", "--bed"]),
        (vec!["--set", "particles.radius=0.4"], vec!["--set", "particles.radius"]),
    ];
    for (args, expect) in cases {
        let mut all = vec!["drag-arrays", "--out", o];
        all.extend(&args);
        let r = dlm(&all);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "{args:?} was accepted");
        assert!(err.starts_with("error:"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        for e in expect {
            assert!(err.contains(e), "{args:?}: the message does not name {e:?}: {err}");
        }
    }
    // A folder with an earlier table is refused without --overwrite.
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("drag-arrays.csv"), "x\n").unwrap();
    let r = dlm(&["drag-arrays", "--out", o, "--max-time", "0.01"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success() && err.contains("--overwrite"), "{err}");
}
