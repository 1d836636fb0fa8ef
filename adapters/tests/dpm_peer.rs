//! The DPMFoam case writer, run by the real DPMFoam v1912 for a few steps.

mod common;

use adapters::foam::*;
use common::*;
use std::process::Command;

fn case() -> DpmCase {
    // 36 nylon spheres (d = 6.35 mm) on a square lattice (gap 3 %) in the mid-plane of the
    // 6.858 mm slab of docs/peers.md's liquid study, 3 rows of 12.
    let (d, t) = (0.00635, 0.006858);
    let s = 1.03 * d;
    let mut pos = Vec::new();
    for k in 0..3 {
        for j in 0..12 {
            pos.push([
                t / 2.0,
                0.5 * s + j as f64 * s + 0.001,
                0.5 * s + k as f64 * s,
            ]);
        }
    }
    DpmCase {
        box_lo: [0.0; 3],
        box_hi: [t, 0.0816, 0.1],
        cells: [1, 4, 5],
        fluid: DpmFluid {
            name: "water".into(),
            density: 1000.0,
            kinematic_viscosity: 1e-6,
            liquid: true,
            steady_alpha_ddt: true,
        },
        particles: DpmParticles {
            positions: pos,
            diameter: d,
            density: 1140.0,
            youngs_modulus: 1e8,
            poisson_ratio: 0.35,
            restitution: 0.97,
            friction: 0.09,
        },
        inflow_velocity: 0.05,
        periodic: [false, false],
        drag: DpmDrag::ErgunWenYu,
        gravity: [0.0, 0.0, -9.81],
        dt: 2e-4,
        end_time: 0.002,
        write_interval: 0.001,
    }
}

/// `write_dpm_case` writes the liquid–solid set-up; `./Allrun` (blockMesh + DPMFoam) runs 10
/// steps of 2e-4 s to the end ("End" in log.DPMFoam, no FOAM FATAL). Then, on the files
/// DPMFoam itself wrote at t = 0.002: `read_cloud` gives the 36 injected particles (origId
/// 0..35; `d` is written in the compact `36{0.00635}` form and reads as 0.00635 exactly), each
/// within 1 mm of its injection point (no blow-up in 10 steps); `U.water` (20 cells) is finite
/// with |U| < 0.5 m/s; `alpha.water` lies in (0, 1]. A case whose cells are narrower than
/// 3 d is refused naming gotcha 6. `DpmParticles::from_frame` reproduces the particles from a
/// frame and refuses a frame with a 1 % larger sphere, naming it.
#[test]
fn dpmfoam_runs_the_written_case() {
    require("DPMFoam", "openfoam");
    require("blockMesh", "openfoam");
    let dir = tempfile::tempdir().unwrap();
    let c = case();
    write_dpm_case(dir.path(), &c).unwrap();
    let fv = std::fs::read_to_string(dir.path().join("system/fvSchemes")).unwrap();
    assert!(fv.contains("ddt(alpha.water) steadyState"));
    let mut cmd = Command::new("sh");
    cmd.arg("./Allrun")
        .env("WM_PROJECT_DIR", "/usr/share/openfoam");
    let t0 = std::time::Instant::now();
    run(dir.path(), "Allrun", &mut cmd);
    println!("Allrun: {:.1} s", t0.elapsed().as_secs_f64());
    let log = std::fs::read_to_string(dir.path().join("log.DPMFoam")).unwrap();
    assert!(
        log.lines().any(|l| l.trim() == "End") && !log.contains("FOAM FATAL"),
        "DPMFoam did not finish:\n{log}"
    );
    let t = dir.path().join("0.002");
    let dfile = std::fs::read_to_string(t.join("lagrangian/kinematicCloud/d")).unwrap();
    assert!(
        dfile.contains("36{0.00635}"),
        "expected the compact uniform form in d:\n{dfile}"
    );
    let f = read_cloud(&t, "kinematicCloud").unwrap();
    assert_eq!(f.id, (0..36).collect::<Vec<u64>>());
    assert!(f.radius.iter().all(|&r| r == 0.5 * 0.00635));
    for (i, x) in f.position.iter().enumerate() {
        let x0 = c.particles.positions[i];
        let dist =
            ((x[0] - x0[0]).powi(2) + (x[1] - x0[1]).powi(2) + (x[2] - x0[2]).powi(2)).sqrt();
        assert!(dist < 1e-3, "particle {i} moved {dist} m in 10 steps");
    }
    let u = read_field(&t.join("U.water"))
        .unwrap()
        .internal
        .vectors(20)
        .unwrap();
    assert_eq!(u.len(), 20);
    assert!(
        u.iter().all(|v| v.iter().all(|x| x.is_finite())
            && (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() < 0.5),
        "{u:?}"
    );
    let a = read_field(&t.join("alpha.water"))
        .unwrap()
        .internal
        .scalars(20)
        .unwrap();
    assert!(a.iter().all(|&x| x > 0.0 && x <= 1.0), "{a:?}");

    let mut frame =
        adapters::ParticleFrame::at_rest(c.particles.positions.clone(), vec![0.5 * 0.00635; 36]);
    let dp = DpmParticles::from_frame(&frame, 1140.0, 1e8, 0.35, 0.97, 0.09).unwrap();
    assert_eq!(dp, c.particles);
    frame.radius[5] *= 1.01;
    let e = DpmParticles::from_frame(&frame, 1140.0, 1e8, 0.35, 0.97, 0.09)
        .unwrap_err()
        .to_string();
    assert!(e.contains("particle 5"), "{e}");

    let mut bad = case();
    bad.cells = [1, 8, 5];
    let e = write_dpm_case(&dir.path().join("bad"), &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("gotcha 6"), "{e}");
}

/// Sides marked periodic become `cyclic` patch pairs, and the real DPMFoam wraps a particle
/// across them: one sphere (d = 6.35 mm) injected 0.33 mm from the x-hi and y-hi sides of a
/// 2 × 2 × 3-cell box (cells 20 mm ≥ 3 d) moving at (0.5, 0.5, 0) m/s (the injection's `U0`)
/// runs 50 steps of 2e-4 s to the end, and at t = 0.01 s it sits within 20 mm of the x-lo and
/// y-lo sides (it travelled a few mm outward, against its drag, and came back in on the other
/// side), inside the box, with the fluid finite. The mesh's `boundary` file lists the four
/// cyclic patches, each naming its neighbour, and no `walls` patch.
#[test]
fn dpmfoam_wraps_a_particle_across_cyclic_sides() {
    require("DPMFoam", "openfoam");
    require("blockMesh", "openfoam");
    let dir = tempfile::tempdir().unwrap();
    let (l, d) = (0.04, 0.00635);
    let mut c = case();
    c.box_hi = [l, l, 0.06];
    c.cells = [2, 2, 3];
    c.periodic = [true, true];
    c.inflow_velocity = 0.0;
    c.particles.positions = vec![[l - 0.5 * d - 0.00033, l - 0.5 * d - 0.00033, 0.03]];
    c.end_time = 0.01;
    c.write_interval = 0.01;
    write_dpm_case(dir.path(), &c).unwrap();
    let props = dir.path().join("constant/kinematicCloudProperties");
    let text = std::fs::read_to_string(&props).unwrap();
    assert!(text.contains("U0 (0 0 0);"), "{text}");
    std::fs::write(&props, text.replace("U0 (0 0 0);", "U0 (0.5 0.5 0);")).unwrap();
    let mut cmd = Command::new("sh");
    cmd.arg("./Allrun").env("WM_PROJECT_DIR", "/usr/share/openfoam");
    run(dir.path(), "Allrun", &mut cmd);
    let log = std::fs::read_to_string(dir.path().join("log.DPMFoam")).unwrap();
    assert!(log.lines().any(|l| l.trim() == "End") && !log.contains("FOAM FATAL"), "DPMFoam did not finish:\n{log}");
    let boundary = std::fs::read_to_string(dir.path().join("constant/polyMesh/boundary")).unwrap();
    for (p, nb) in [("xlo", "xhi"), ("xhi", "xlo"), ("ylo", "yhi"), ("yhi", "ylo")] {
        let at = boundary.find(&format!("    {p}\n")).unwrap_or_else(|| panic!("no patch {p}:\n{boundary}"));
        let entry = &boundary[at..at + boundary[at..].find('}').unwrap()];
        assert!(entry.contains("type            cyclic;") && entry.contains(&format!("neighbourPatch  {nb};")), "{entry}");
    }
    assert!(!boundary.contains("walls"), "{boundary}");
    let t = dir.path().join("0.01");
    let f = read_cloud(&t, "kinematicCloud").unwrap();
    assert_eq!(f.id, vec![0]);
    let x = f.position[0];
    assert!(x[0] > 0.0 && x[0] < 0.02 && x[1] > 0.0 && x[1] < 0.02, "the particle did not wrap: at {x:?}");
    assert!(x[2] > 0.0 && x[2] < 0.06, "{x:?}");
    let u = read_field(&t.join("U.water")).unwrap().internal.vectors(12).unwrap();
    assert!(u.iter().all(|v| v.iter().all(|x| x.is_finite())), "{u:?}");
}
