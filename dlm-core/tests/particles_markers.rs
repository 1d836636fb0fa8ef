//! The marker surface (`particles.boundary = "markers"`, module `particles::markers`), run as
//! `dlm run` runs a scene (`Simulation::run`): what it is validated for, measured against
//! published references or exact relations (docs/surface-study.md, "The marker surface").
//!
//! - fixed bodies: the steady drag of a square cylinder array does not depend on where the body
//!   sits in its cell, and converges in h (Sangani & Acrivos, docs/references.md); a cylinder in
//!   a channel gives Schäfer & Turek's drag and lift;
//! - prescribed motion: a disk towed through a channel has a drag independent of the step;
//! - a settling sphere (ten Cate E1) and a rising light disk: speeds independent of the step;
//! - a sphere driven towards a wall: Brenner's drag down to a gap of 2 h;
//! - free bodies: the default scene's 12 disks settle and come to rest without spin-up (where the
//!   sharp surface diverges).

use dem_collisions::Angular;
use dlm_core::D2;
use dlm_core::scene;
use dlm_core::sim::Simulation;
use std::path::Path;

/// `read` of the run of `text` to its end at the steps `coarse` and `fine` (`time.dt`).
fn at_two_steps(text: &str, coarse: f64, fine: f64, read: impl Fn(&Simulation<D2>) -> f64) -> (f64, f64) {
    let at = |dt: f64| read(&run(text, &[format!("time.dt={dt}")]));
    (at(coarse), at(fine))
}

/// Run a 2D scene text to its end; returns the simulation.
fn run(text: &str, sets: &[String]) -> Simulation<D2> {
    let params = scene::load_str(text, Path::new("markers.toml"), sets).unwrap();
    let mut sim = Simulation::<D2>::build(params).unwrap();
    let out = tempfile::tempdir().unwrap();
    sim.run(out.path(), None, None, false, |_, _| Ok(())).unwrap();
    sim
}

/// The shipped ten Cate E1 scene (docs/references.md) at d = 6 h with the marker surface, to
/// t = 1.6 s, at Δt = 5 ms and 1.25 ms (particle Courant numbers about 0.066 and 0.017): the
/// largest settling speed changes by less than 0.5 % (measured 0.03462 and 0.03449 m/s, 0.37 %;
/// the volume fraction's changes by 2.9 % between Courant 0.1 and 0.025). The speed itself is
/// within 1.5 % of the plateau of ten Cate's measured trajectory, 0.0345 m/s (Figure 5a; Table 2's
/// maximum 0.0360 is 4 % above it, docs/accuracy.md): measured −0.03 % (0.03481 at d = 12 h).
#[test]
fn settling_sphere_speed_does_not_depend_on_the_step() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/ten-cate-e1.toml");
    let umax = |dt: f64| {
        let sets = ["grid.h=0.0025".to_string(), format!("time.dt={dt}"), "time.until=1.6".into(), "particles.boundary=markers".into(), "output={ every_steps = 1 }".into()];
        let params = scene::load(Path::new(scene), &sets).unwrap();
        let mut sim = Simulation::<dlm_core::D3>::build(params).unwrap();
        let out = tempfile::tempdir().unwrap();
        let mut vmax: f64 = 0.0;
        sim.run(out.path(), None, None, false, |s, info| {
            if info.is_some() {
                vmax = vmax.max(-s.particles.as_ref().unwrap().particles[0].velocity[2]);
            }
            Ok(())
        })
        .unwrap();
        vmax
    };
    let (coarse, fine) = (umax(0.005), umax(0.00125));
    eprintln!("ten Cate E1, d = 6 h, markers: u_max {coarse:.5} (Δt 5 ms), {fine:.5} (1.25 ms), {:+.2} %; {:+.2} % vs 0.0345", (coarse / fine - 1.0) * 100.0, (fine / 0.0345 - 1.0) * 100.0);
    assert!((coarse / fine - 1.0).abs() < 0.005, "{coarse} vs {fine}");
    assert!((fine / 0.0345 - 1.0).abs() < 0.015, "{fine}");
}

/// One fixed cylinder of volume fraction `phi` in a periodic unit cell of `n` × `n` cells, at
/// `offset` cells from the centre, driven by a body force f = 1 (ρf = ν = 1) to its steady state
/// (the shipped array scene's criterion, 1e-4 per unit time): F/(μU) = f L²/U, and the time the
/// run stopped.
fn cylinder_array(phi: f64, n: usize, offset: [f64; 2]) -> (f64, f64) {
    let h = 1.0 / n as f64;
    let radius = (phi / std::f64::consts::PI).sqrt();
    let c = [0.5 + offset[0] * h, 0.5 + offset[1] * h];
    let text = format!(
        "[grid]\nbox = [1.0, 1.0]\nh = {h:?}\n[fluid]\ndensity = 1.0\nviscosity = 1.0\nbody_force = [1.0, 0.0]\n\
         [boundaries]\ndefault = {{ type = \"periodic\" }}\n[time]\ndt = {:?}\nuntil = 40.0\nsteady = 1e-4\n[output]\ninterval = 1000.0\n\
         [particles]\nradius = {radius:?}\ndensity = 1.0\nkind = \"fixed\"\nboundary = \"markers\"\n[[particles.list]]\nposition = [{:?}, {:?}]\n",
        2.0 * h * h,
        c[0],
        c[1]
    );
    let sim = run(&text, &[]);
    (1.0 / sim.mean_velocity()[0], sim.fluid.time)
}

/// The square cylinder array φ = 0.4 (Sangani & Acrivos 217.89; not in the set the default
/// retraction was fitted on; neighbours 6 h apart at 16 cells per diameter) at 8, 16 and 32 cells
/// per diameter: the error falls with an observed order of at least 1.5 from 8 to 32 (the issue's
/// target) and is within 1 % at 32. Measured: +4.39, +1.60, +0.34 % (order 1.82). With a constant
/// retraction 0.35 the array φ = 0.3 gave +4.27, −0.50 and −0.96 %: no order.
#[test]
fn cylinder_array_drag_converges() {
    let cells = [11usize, 22, 45];
    let e: Vec<f64> = cells.iter().map(|&n| cylinder_array(0.4, n, [0.3, 0.1]).0 / 217.89 - 1.0).collect();
    let order = (e[0].abs() / e[2].abs()).ln() / (cells[2] as f64 / cells[0] as f64).ln();
    eprintln!("cylinder array φ = 0.4, markers: error {:+.2} / {:+.2} / {:+.2} % at 8 / 16 / 32 cells per diameter, order {order:.2}", e[0] * 100.0, e[1] * 100.0, e[2] * 100.0);
    assert!(e[0] > e[1] && e[1] > e[2].abs(), "not converging: {e:?}");
    assert!(order >= 1.5, "order {order}");
    assert!(e[2].abs() < 0.01, "{}", e[2]);
}

/// Square array of fixed cylinders, φ = 0.5 (gap 0.2 L = 4 h between neighbours), d = 16 h.
/// The drag at three sub-cell positions against their mean: within 1 % (the target;
/// the volume-fraction surface: −18.7 % … +20.3 %). The mean against Sangani &
/// Acrivos's 532.55 validates the retraction (fitted on φ = 0.1 and 0.3) where neighbours are
/// only 4 h apart: the kernels of the facing surfaces overlap there and the gap acts narrower,
/// so the drag is high: measured +3.44 % (largest deviation from the mean 0.52 %), checked
/// within 5 %.
#[test]
fn cylinder_array_drag_does_not_depend_on_the_position() {
    let mut k = Vec::new();
    for o in [[0.0, 0.0], [0.25, 0.0], [0.5, 0.5]] {
        let (kk, t) = cylinder_array(0.5, 20, o);
        let u = 1.0 / kk;
        let sim_time = t;
        eprintln!("cylinder array φ = 0.5, offset {o:?} h: F/(μU) = {:.3} ({:+.2} % vs 532.55), t = {sim_time:.2}", 1.0 / u, (1.0 / u / 532.55 - 1.0) * 100.0);
        assert!(sim_time < 40.0, "no steady state by t = 40");
        k.push(1.0 / u);
    }
    let mean = k.iter().sum::<f64>() / k.len() as f64;
    let dev = k.iter().map(|x| (x / mean - 1.0).abs()).fold(0.0, f64::max);
    eprintln!("mean {mean:.3} ({:+.2} %), largest deviation from the mean {:.2} %", (mean / 532.55 - 1.0) * 100.0, dev * 100.0);
    assert!(dev < 0.01, "position dependence {dev}");
    assert!((mean / 532.55 - 1.0).abs() < 0.05, "mean {mean}");
}

/// The shipped Schäfer & Turek 2D-1 scene (a fixed cylinder in a channel at Re = 20, D = 20 h,
/// the marker surface), run to its steady state: c_D within 1 % of 5.5795 and c_L within 5 % of
/// 0.010619 (docs/references.md; the targets). Measured: c_D −0.22 %, c_L +2.1 %; the
/// volume fraction's lift at this resolution is +46 % off, the interpolated surface's +3 … +40 %
/// over D/h 16–32 (docs/surface-study.md).
#[test]
fn schaefer_turek_2d1_drag_and_lift() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/schaefer-turek-2d1.toml");
    let params = scene::load(Path::new(scene), &[]).unwrap();
    let mut sim = Simulation::<D2>::build(params).unwrap();
    let out = tempfile::tempdir().unwrap();
    sim.run(out.path(), None, None, false, |_, _| Ok(())).unwrap();
    let f = sim.particles.as_ref().unwrap().particles[0].force;
    let q = 0.5 * 0.2 * 0.2 * 0.1;
    let (cd, cl) = (f[0] / q, f[1] / q);
    eprintln!("Schäfer–Turek 2D-1, D = 20 h: c_D {cd:.5} ({:+.3} %), c_L {cl:.6} ({:+.2} %), steady at t = {:.2}", (cd / 5.579535 - 1.0) * 100.0, (cl / 0.010619 - 1.0) * 100.0, sim.fluid.time);
    assert!(sim.fluid.time < 40.0, "no steady state by t = 40");
    assert!((cd / 5.579535 - 1.0).abs() < 0.01, "c_D {cd}");
    assert!((cl / 0.010619 - 1.0).abs() < 0.05, "c_L {cl}");
}

/// A disk (d = 0.2, d = 10 h) towed down a 2 × 4 channel at 1.2 (ν = 0.01: Re = 24) from rest;
/// the drag at t = 1 with Δt = 1e-3 and 2.5e-4 (particle Courant numbers 0.06 and 0.015)
/// agrees within 2.5 % (measured 2.03 %; with the multiplier kept
/// on the faces instead of the markers the smaller step diverged).
#[test]
fn towed_disk_drag_does_not_depend_on_the_step() {
    let text = "[grid]\nbox = [2.0, 4.0]\nh = 0.02\n[fluid]\ndensity = 1.0\nviscosity = 0.01\n[boundaries]\ndefault = { type = \"wall\" }\n\
                [time]\ndt = 0.001\nuntil = 1.0\n[output]\ninterval = 1000.0\n[particles]\nradius = 0.1\ndensity = 1.01\nkind = \"prescribed\"\n\
                motion = { velocity = [0.0, -1.2] }\nboundary = \"markers\"\n[[particles.list]]\nposition = [1.0, 3.0]\n";
    let (coarse, fine) = at_two_steps(text, 1e-3, 2.5e-4, |sim| sim.particles.as_ref().unwrap().particles[0].force[1]);
    eprintln!("towed disk drag at t = 1: Δt = 1e-3 {coarse:.5}, Δt = 2.5e-4 {fine:.5} ({:+.2} %)", (coarse / fine - 1.0) * 100.0);
    assert!(fine > 0.0 && (coarse / fine - 1.0).abs() < 0.025, "{coarse} vs {fine}");
}

/// The default scene (12 disks, ρs/ρf = 1.1, d = 9.6 h, seed repulsion) with the marker surface:
/// completes to t = 2 with every disk on the floor (mean centre height below 0.1 at t = 2:
/// measured 0.080; the volume fraction gives 0.082) and no spin-up (largest |ω| measured
/// 16.0 rad/s over the run; the volume fraction 19.0; the sharp surface diverges at t = 1.09 after
/// a disk spins up).
#[test]
fn default_scene_settles_without_spin_up() {
    let params = scene::load_str(dlm_core::scene::DEFAULT_SCENE, Path::new("default.toml"), &["particles.boundary=markers".into()]).unwrap();
    let mut sim = Simulation::<D2>::build(params).unwrap();
    let out = tempfile::tempdir().unwrap();
    let mut max_w: f64 = 0.0;
    sim.run(out.path(), None, None, false, |s, info| {
        if info.is_some() {
            for p in &s.particles.as_ref().unwrap().particles {
                max_w = max_w.max(p.angular_velocity.abs());
            }
        }
        Ok(())
    })
    .unwrap();
    let ps = &sim.particles.as_ref().unwrap().particles;
    let mean_y = ps.iter().map(|p| p.position[1]).sum::<f64>() / ps.len() as f64;
    eprintln!("default scene, markers: t = {:.3}, mean height {mean_y:.4}, largest |ω| {max_w:.2}", sim.fluid.time);
    assert!((sim.fluid.time - 2.0).abs() < 1e-9);
    assert!(mean_y < 0.1, "{mean_y}");
    assert!(max_w < 30.0, "{max_w}");
}

/// A light disk (ρs/ρf = 0.5, d = 8 h) rising in a closed channel 0.5 × 3 (ν = 0.05, g = 100,
/// Re ≈ 1.4) reaches a steady speed, the same with Δt = 4e-3 and 1e-3 within 0.5 % (measured
/// 0.5557 and 0.5552, 0.08 %). With the marker surface light particles keep the lagged
/// multiplier (the volume fraction cannot: it diverges, and its plain projection leaves a slip
/// layer of thickness √(νΔt), here about a cell: 0.851 at Δt = 4e-3).
#[test]
fn light_disk_rises_at_a_speed_independent_of_the_step() {
    let text = "[grid]\nbox = [0.5, 3.0]\ncells = [32, 192]\n[fluid]\ndensity = 1.0\nviscosity = 0.05\ngravity = [0.0, -100.0]\n\
                [boundaries]\ndefault = { type = \"wall\" }\n[time]\ndt = 0.004\nuntil = 2.0\n[output]\ninterval = 1000.0\n\
                [particles]\nradius = 0.0625\ndensity = 0.5\nkind = \"free\"\nboundary = \"markers\"\n[[particles.list]]\nposition = [0.25, 0.6]\n";
    let (coarse, fine) = at_two_steps(text, 4e-3, 1e-3, |sim| sim.particles.as_ref().unwrap().particles[0].velocity[1]);
    eprintln!("light disk rising speed at t = 2: Δt = 4e-3 {coarse:.5}, Δt = 1e-3 {fine:.5} ({:+.2} %)", (coarse / fine - 1.0) * 100.0);
    assert!(fine > 0.0 && (coarse / fine - 1.0).abs() < 0.005, "{coarse} vs {fine}");
}

/// A run with the marker surface resumed from a checkpoint ends bitwise where the uninterrupted
/// run ends (the markers' multiplier is in the checkpoint, array `particles_marker_lag`): the
/// default scene, 160 steps straight, and 100 + 60 after a resume from the checkpoint at 100.
#[test]
fn resumed_marker_run_is_bitwise() {
    let sets = ["particles.boundary=markers".to_string(), "checkpoint={ every_steps = 50 }".into()];
    let build = || Simulation::<D2>::build(scene::load_str(dlm_core::scene::DEFAULT_SCENE, Path::new("default.toml"), &sets).unwrap()).unwrap();
    let (full, part) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mut a = build();
    a.run(full.path(), None, Some(160), false, |_, _| Ok(())).unwrap();
    build().run(part.path(), None, Some(100), false, |_, _| Ok(())).unwrap();
    let mut b = build();
    b.run(part.path(), None, Some(160), true, |_, _| Ok(())).unwrap();
    let state = |s: &Simulation<D2>| s.particles.as_ref().unwrap().particles.iter().map(|p| (p.position, p.velocity, p.angular_velocity)).collect::<Vec<_>>();
    assert_eq!(a.fluid.step_count, b.fluid.step_count);
    assert_eq!(state(&a), state(&b));
    assert_eq!(a.fluid.vel.u, b.fluid.vel.u);
}

/// Brenner's (1961) exact Stokes drag factor λ = F/(6πμRU) of a sphere moving towards a plane
/// wall, its centre `zc_over_r` radii from the wall: λ = (4/3) sinh α Σₙ n(n+1)/((2n−1)(2n+3)) ·
/// [(2 sinh(2n+1)α + (2n+1) sinh 2α)/(4 sinh²(n+½)α − (2n+1)² sinh²α) − 1], cosh α = z/R
/// (docs/references.md; λ = 2.1255 at a gap of R, 3.2054 at R/2, 11.459 at R/10).
fn brenner_wall_factor(zc_over_r: f64) -> f64 {
    let a = zc_over_r.acosh();
    let mut sum = 0.0;
    for n in 1..2000 {
        let n = n as f64;
        if (2.0 * n + 1.0) * a > 600.0 {
            break;
        }
        let num = 2.0 * ((2.0 * n + 1.0) * a).sinh() + (2.0 * n + 1.0) * (2.0 * a).sinh();
        let den = 4.0 * ((n + 0.5) * a).sinh().powi(2) - (2.0 * n + 1.0).powi(2) * a.sinh().powi(2);
        sum += n * (n + 1.0) / ((2.0 * n - 1.0) * (2.0 * n + 3.0)) * (num / den - 1.0);
    }
    4.0 / 3.0 * a.sinh() * sum
}

/// `dlm run` of a one-sphere 3D scene: the sphere's (height, vertical force, vertical velocity)
/// after every step.
fn run_one_sphere(text: &str, name: &str) -> Vec<(f64, f64, f64)> {
    let params = scene::load_str(text, Path::new(name), &[]).unwrap();
    let mut sim = Simulation::<dlm_core::D3>::build(params).unwrap();
    let out = tempfile::tempdir().unwrap();
    let mut samples = Vec::new();
    sim.run(out.path(), None, None, false, |s, info| {
        if info.is_some() {
            let p = &s.particles.as_ref().unwrap().particles[0];
            samples.push((p.position[2], p.force[2], p.velocity[2]));
        }
        Ok(())
    })
    .unwrap();
    samples
}

/// The sample whose gap to the floor (in radii r) is nearest `gap`.
fn nearest_gap(samples: &[(f64, f64, f64)], r: f64, gap: f64) -> &(f64, f64, f64) {
    samples.iter().min_by(|a, b| ((a.0 - r) / r - gap).abs().total_cmp(&((b.0 - r) / r - gap).abs())).unwrap()
}

/// A sphere (d = 1, d = 8 h) driven at U = 0.01 (Re = 0.01) towards the floor of a closed
/// 6 d × 6 d × 4 d box, from a gap of 2 R to R/2: its resolved drag against Brenner's exact
/// factor for a single wall, at gaps of R and R/2 (4 h and 2 h), within 3 %. Measured at Δt =
/// 0.05: +1.5 % and −2.0 % (Δt = 0.0125: +2.1 %, −0.35 %; the other walls add about 1.5 % at a gap
/// of R, from the same run in an 8 × 8 × 6 box: −0.04 %). Below 2 h the resolved drag falls behind
/// (−12 % at 1 h, −40 % at 0.4 h at this step) and the `[lubrication]` film takes over
/// (docs/surface-study.md, "Narrow gaps").
#[test]
fn sphere_approaching_a_wall_has_brenners_drag() {
    let text = "[grid]\nbox = [6.0, 6.0, 4.0]\ncells = [48, 48, 32]\n[fluid]\ndensity = 1.0\nviscosity = 1.0\ngravity = [0.0, 0.0, 0.0]\n\
                [boundaries]\ndefault = { type = \"wall\" }\n[time]\ndt = 0.05\nuntil = 75.0\n[output]\ninterval = 1000.0\n\
                [particles]\nradius = 0.5\ndensity = 1.0\nkind = \"prescribed\"\nmotion = { velocity = [0.0, 0.0, -0.01] }\nboundary = \"markers\"\n\
                [[particles.list]]\nposition = [3.0, 3.0, 1.5]\n";
    let samples = run_one_sphere(text, "wall-approach.toml");
    let (r, stokes) = (0.5, 6.0 * std::f64::consts::PI * 0.5 * 0.01);
    for gap in [1.0, 0.5] {
        let &(z, fz, _) = nearest_gap(&samples, r, gap);
        let (lambda, exact) = (fz / stokes, brenner_wall_factor(z / r));
        eprintln!("sphere towards a wall, gap {:.3} R: F/(6πμRU) = {lambda:.4}, Brenner {exact:.4} ({:+.2} %)", (z - r) / r, (lambda / exact - 1.0) * 100.0);
        assert!((lambda / exact - 1.0).abs() < 0.03, "gap {gap} R: {lambda} against {exact}");
    }
}

/// The lubrication film's takeover on the marker surface: a free sphere (d = 1, d = 8 h,
/// ρs/ρf = 3, Stokes speed U₀ = 0.04, Re 0.04) settling onto the floor of the closed 6 d × 6 d ×
/// 4 d box, from a gap of 0.7 R, with the `[lubrication]` film below 1 h and its default
/// resolved-film widening s = 0.25 h (`particles::lubrication`): its total drag, U₀/U (the motion
/// is quasi-steady), against Brenner's factor at gaps of 0.15, 0.1, 0.06 and 0.04 R (0.6 h …
/// 0.16 h), within 6 %. The widening was fitted on the same sphere at ρs/ρf = 1.5 (four times
/// slower); measured: −3.1, −3.0, −2.3, −0.7 % (from a gap of 4 R: −2.9, −2.8, −2.1, −0.6 %; the
/// film subtracted at the cutoff instead, λ(δ) − λ(δc): +17 … +25 %; docs/surface-study.md,
/// "Narrow gaps").
#[test]
fn settling_sphere_has_brenners_drag_through_the_film() {
    let text = "[grid]\nbox = [6.0, 6.0, 4.0]\ncells = [48, 48, 32]\n[fluid]\ndensity = 1.0\nviscosity = 1.0\ngravity = [0.0, 0.0, -0.36]\n\
                [boundaries]\ndefault = { type = \"wall\" }\n[time]\ndt = 0.05\nuntil = 70.0\n[output]\ninterval = 1000.0\n\
                [particles]\nradius = 0.5\ndensity = 3.0\nkind = \"free\"\n[[particles.list]]\nposition = [3.0, 3.0, 0.85]\n\
                [lubrication]\ncutoff_cells = 1.0\nroughness = 0.01\n\
                [collisions]\nmodel = \"spring-dashpot\"\nrestitution = 0.9\ncontact_time = 0.5\n";
    let samples = run_one_sphere(text, "film-settling.toml");
    let r: f64 = 0.5;
    // U₀ = (ρs − ρf) g V / (6πμR).
    let u0 = 2.0 * 0.36 * (4.0 / 3.0) * std::f64::consts::PI * r.powi(3) / (6.0 * std::f64::consts::PI * r);
    for gap in [0.15, 0.1, 0.06, 0.04] {
        let &(z, _, vz) = nearest_gap(&samples, r, gap);
        assert!(((z - r) / r - gap).abs() < 0.1 * gap, "no sample near a gap of {gap} R");
        let (lambda, exact) = (u0 / -vz, brenner_wall_factor(z / r));
        eprintln!("settling through the film, gap {:.3} R: U₀/U = {lambda:.3}, Brenner {exact:.3} ({:+.2} %)", (z - r) / r, (lambda / exact - 1.0) * 100.0);
        assert!((lambda / exact - 1.0).abs() < 0.06, "gap {gap} R: {lambda} against {exact}");
    }
}

/// A torque-free sphere in simple shear spins at half the shear rate (Stokes flow, unbounded:
/// ω = γ̇/2 whatever its radius). A free sphere (d = 1 = 8 h) midway between two walls 8 d
/// apart sliding at ∓0.04 (γ̇ = 0.01, Re 0.01), periodic in x and y: ω_y within 1 % of γ̇/2 at
/// t = 20 (measured 0.9998 γ̇/2; with walls 4 d apart 0.9938, the walls' own effect; the volume
/// fraction 1.0014 there). The marker surface's rotating-sphere torque is 5.3 % low
/// (`particles_hard_cases.rs`); this says the fluid at its markers co-rotates with the body, so a
/// scaled rotational lever arm would not be a cure (docs/accuracy.md, "The rotating sphere").
#[test]
fn free_sphere_in_shear_spins_at_half_the_shear_rate() {
    let text = "[grid]\nbox = [8.0, 8.0, 8.0]\ncells = [64, 64, 64]\n[fluid]\ndensity = 1.0\nviscosity = 1.0\ngravity = [0.0, 0.0, 0.0]\n\
                [boundaries]\nx-lo = { type = \"periodic\" }\nx-hi = { type = \"periodic\" }\ny-lo = { type = \"periodic\" }\ny-hi = { type = \"periodic\" }\n\
                z-lo = { type = \"wall\", velocity = [-0.04, 0.0, 0.0] }\nz-hi = { type = \"wall\", velocity = [0.04, 0.0, 0.0] }\n\
                [time]\ndt = 0.05\nuntil = 20.0\n[output]\ninterval = 1000.0\n\
                [particles]\nradius = 0.5\ndensity = 1.0\nkind = \"free\"\n[[particles.list]]\nposition = [4.03, 3.97, 4.0]\n";
    let params = scene::load_str(text, Path::new("shear.toml"), &[]).unwrap();
    let mut sim = Simulation::<dlm_core::D3>::build(params).unwrap();
    let out = tempfile::tempdir().unwrap();
    sim.run(out.path(), None, None, false, |_, _| Ok(())).unwrap();
    let w = sim.particles.as_ref().unwrap().particles[0].angular_velocity.to_xyz();
    let half = 0.5 * 0.08 / 8.0;
    eprintln!("free sphere in shear: ω_y = {:.6} = {:.4} γ̇/2 (ω_x {:.1e}, ω_z {:.1e})", w[1], w[1] / half, w[0], w[2]);
    assert!((w[1] / half - 1.0).abs() < 0.01, "ω_y = {} against γ̇/2 = {half}", w[1]);
    assert!(w[0].abs() < 1e-3 * half && w[2].abs() < 1e-3 * half, "spin off the vorticity axis: {w:?}");
}
