//! Stokes drag of periodic arrays of fixed bodies (docs/references.md, "Stokes drag of periodic
//! arrays"): a fully periodic box with one fixed sphere (simple cubic array) or disk (square
//! array of cylinders), the flow driven by a body force f on the whole box. At steady state the
//! drag per body is F = ρf f L^D exactly (the body force also acts on the fictitious fluid
//! inside the body, so the global balance is the array's pressure-gradient balance), and
//! U is the superficial velocity (the box mean of u, solid included). Reynolds numbers are
//! ~1e-2, so the result is the Stokes value to < 0.1 %.
//!
//! Each array is a scene run the way `dlm run` runs it (`Simulation::run`).
//!
//! Units: L = 1, ρf = 1, ν = 1, f = 1.

use dlm_core::grid::MacGrid;
use dlm_core::particles::SurfaceTreatment;
use dlm_core::scene;
use dlm_core::sim::Simulation;
use dlm_core::{D2, D3, Dim};
use std::path::Path;
use std::f64::consts::PI;

/// Outcome of one array run.
struct ArrayRun {
    /// Superficial velocity.
    u_sup: f64,
    /// −∫λ (x component) at the end.
    force_lambda: f64,
    /// ρf f L^D.
    force_balance: f64,
    /// Worst per-step mismatch of the fluid momentum balance, relative to F Δt.
    momentum_mismatch: f64,
    /// Steps taken.
    steps: usize,
}

/// Fluid x-momentum over the unique faces (periodic duplicate face n excluded).
fn momentum_x<D: Dim>(grid: &MacGrid<D>, u: &[f64]) -> f64 {
    let fd = grid.face_dims(0);
    let mut s = 0.0;
    for (q, v) in u.iter().enumerate() {
        if q % fd[0] < grid.n[0] {
            s += v;
        }
    }
    s * grid.cell_volume()
}

/// Run the periodic array with `n` cells per side and a body of the given radius (L = 1) to
/// steady state (relative change of U below 1e-6 per unit of ν t / L² · 1/50), at
/// ν Δt / h² = `courant_visc`, the body centred at the box centre.
fn run_array<D: Dim>(n: usize, radius: f64, courant_visc: f64) -> ArrayRun {
    run_array_at::<D>(n, radius, courant_visc, [0.0; 3])
}

/// As [`run_array`], with the body centre moved by `offset` (in cells) from the box centre.
fn run_array_at<D: Dim>(n: usize, radius: f64, courant_visc: f64, offset: [f64; 3]) -> ArrayRun {
    run_array_with::<D>(n, radius, courant_visc, offset, SurfaceTreatment::VolumeFraction)
}

/// As [`run_array_at`], with the given surface treatment: the scene run the way `dlm run` runs
/// it (`Simulation::run`), stopped by the scene's steady criterion (`time.steady = 5e-5`: the
/// box-mean velocity changes by less than 5e-5 of itself per unit time over 10 steps, as 1e-6 per
/// 0.02 time units), the fluid momentum checked after every step.
fn run_array_with<D: Dim>(n: usize, radius: f64, courant_visc: f64, offset: [f64; 3], boundary: SurfaceTreatment) -> ArrayRun {
    let h = 1.0 / n as f64;
    let dt = courant_visc * h * h;
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
    let centre: Vec<f64> = (0..D::N).map(|a| 0.5 + offset[a] * h).collect();
    let mut force = vec![0.0; D::N];
    force[0] = 1.0;
    let surface = match boundary {
        SurfaceTreatment::VolumeFraction => "volume-fraction",
        SurfaceTreatment::Interpolated => "interpolated",
        SurfaceTreatment::Markers => "markers",
    };
    let text = format!(
        "[grid]\nbox = [{}]\ncells = [{}]\n[fluid]\ndensity = 1.0\nviscosity = 1.0\nbody_force = [{}]\n\
         [boundaries]\ndefault = {{ type = \"periodic\" }}\n[time]\ndt = {dt:?}\nsteps = 200000\nsteady = 5e-5\n\
         [output]\nevery_steps = 100000000\n[particles]\nradius = {radius:?}\ndensity = 1.0\nkind = \"fixed\"\nboundary = \"{surface}\"\n\
         [[particles.list]]\nposition = [{}]\n",
        list(&vec![1.0; D::N]),
        vec![n.to_string(); D::N].join(", "),
        list(&force),
        list(&centre),
    );
    let params = scene::load_str(&text, Path::new("array.toml"), &["solver.verify=false".into()]).unwrap();
    let mut sim = Simulation::<D>::build(params).unwrap();
    let out = tempfile::tempdir().unwrap();
    let vol = 1.0;
    let (mut p_prev, mut mismatch, mut steps, mut fl) = (0.0, 0.0f64, 0usize, 0.0);
    sim.run(out.path(), None, None, false, |s, info| {
        if info.is_some() {
            let grid = &s.fluid.grid;
            let p1 = momentum_x(grid, &s.fluid.vel.u[0]);
            fl = s.particles.as_ref().unwrap().particles[0].force_lambda[0];
            // ρf d(∫u)/dt = ρf f L^D − F_λ (no walls, periodic).
            mismatch = mismatch.max(((p1 - p_prev) / dt - (vol - fl)).abs() / vol);
            p_prev = p1;
            steps += 1;
        }
        Ok(())
    })
    .unwrap();
    let u = momentum_x(&sim.fluid.grid, &sim.fluid.vel.u[0]) / vol;
    ArrayRun { u_sup: u, force_lambda: fl, force_balance: vol, momentum_mismatch: mismatch, steps }
}

/// K = F / (6πμaU) for the simple cubic array at volume fraction φ.
fn sphere_k(n: usize, phi: f64, courant_visc: f64) -> (f64, ArrayRun) {
    let radius = 0.5 * (6.0 * phi / PI).cbrt();
    let r = run_array::<D3>(n, radius, courant_visc);
    (r.force_balance / (6.0 * PI * radius * r.u_sup), r)
}

/// F/(μU) per unit length for the square array of cylinders at area fraction φ.
fn cylinder_f(n: usize, phi: f64, courant_visc: f64) -> (f64, ArrayRun) {
    let radius = (phi / PI).sqrt();
    let r = run_array::<D2>(n, radius, courant_visc);
    (r.force_balance / r.u_sup, r)
}

/// Zick & Homsy (1982), simple cubic array, φ = 0.064: K = 2.810 (docs/references.md, secondary).
/// At 24 cells per side (d = 11.9 h) the drag must be within 3 % (measured −0.24 %). Note that for
/// a fixed body the steady drag depends on which faces are in the footprint (all of them end up
/// rigid), so it changes in steps with R/h rather than smoothly; see the report. Also checks that −∫λ equals the global balance ρf f L³ at
/// steady state (0.1 %) and that the fluid momentum changes by exactly (ρf f L³ − F_λ)Δt each
/// step (1e-8 relative): the force reported from λ is the momentum the constraint removed from
/// the fluid (the fluid-momentum cross-check of the brief).
#[test]
fn sphere_array_zick_homsy_phi_0064() {
    let (k, r) = sphere_k(24, 0.064, 2.0);
    eprintln!(
        "SC phi=0.064 n=24: K = {k:.4} (Zick-Homsy 2.810, err {:+.2}%), F_lambda/F = {:.5}, steps {}, momentum mismatch {:.2e}",
        (k / 2.810 - 1.0) * 100.0,
        r.force_lambda / r.force_balance,
        r.steps,
        r.momentum_mismatch
    );
    assert!((k / 2.810 - 1.0).abs() < 0.03, "K = {k}");
    assert!((r.force_lambda / r.force_balance - 1.0).abs() < 1e-3);
    assert!(r.momentum_mismatch < 1e-8, "{}", r.momentum_mismatch);
}

/// The steady drag does not depend on the time step (the incremental multiplier removes the
/// O(√(νΔt)) slip of a plain splitting): ν Δt/h² = 0.5 and 2 give the same K within 0.2 %
/// (square array φ = 0.1, d = 11.4 h; the plain projection gave −18 % and −6 % at ν Δt/h² = 0.5
/// and 0.1 in the same set-up).
#[test]
fn steady_drag_independent_of_time_step() {
    let (f1, _) = cylinder_f(32, 0.1, 0.5);
    let (f2, _) = cylinder_f(32, 0.1, 2.0);
    eprintln!("square phi=0.1 n=32: F/(mu U) = {f1:.4} (cv 0.5), {f2:.4} (cv 2)");
    assert!((f1 / f2 - 1.0).abs() < 2e-3);
}

/// The sub-cell positions used to average over where a body sits in its cell: 8 points of a
/// Latin-hypercube-like set, offsets (i + ½)/8 along x and ((3i mod 8) + ½)/8 along y (cells).
fn cell_offsets() -> Vec<[f64; 3]> {
    (0..8).map(|i| [(i as f64 + 0.5) / 8.0, (((3 * i) % 8) as f64 + 0.5) / 8.0, (((5 * i) % 8) as f64 + 0.5) / 8.0]).collect()
}

/// Sangani & Acrivos (1982), square array of cylinders (docs/references.md, secondary; the same
/// Table 1 values are in Basilisk's `cylinders.c` test): F/(μU) = 24.83 (φ = 0.1), 102.90
/// (φ = 0.3), 217.89 (φ = 0.4), at 16 cells per diameter (d ≈ 16 h).
///
/// For a fixed body the steady drag depends on where the body sits in its cell: at steady state
/// every footprint face (solid fraction ≥ 0.05 at R − 0.15 h) is rigid, so the effective body is
/// a set of whole faces that changes in steps as the body moves by a fraction of h (see the
/// particles module doc). The session-1 misses were single positions (the body centred on a grid
/// node or a cell centre): −7.4 % at φ = 0.3 was the low end of a spread. The test therefore
/// asserts on the drag averaged over 8 sub-cell positions ([`cell_offsets`]), which is what a
/// moving particle sees, and bounds the spread. Measured (8 positions, ν Δt/h² = 2, the default
/// retraction 0.15 h; with the former 0.2 h the means were −1.11, −3.27 and −3.54 %):
///
/// | φ | n | d/h | mean | spread (max − min)/ref | tolerance on the mean | bound on the spread |
/// |---|---|---|---|---|---|---|
/// | 0.1 | 45 | 16.1 | +0.01 % | 4.7 % | 1.5 % | 7 % |
/// | 0.3 | 26 | 16.1 | +0.37 % | 14.4 % | 1.5 % | 17 % |
/// | 0.4 | 22 | 15.7 | −0.51 % | 18.4 % | 1.5 % | 22 % |
///
/// All three means meet the 3 % target. The tolerance (1.5 %) is the largest measured error plus
/// 1 %, tighter than the target so that a regression shows. The mean still moves with R/h at a
/// fixed position set: at d ≈ 14–24 h it stays within 1 % for φ = 0.1 and 0.3, while φ = 0.4
/// gives −3.5 % at n = 20 (d = 14.3 h) and −1.8 % at n = 34 (docs/accuracy.md).
#[test]
fn cylinder_array_sangani_acrivos() {
    let mut results = Vec::new();
    for (phi, reference, n, tol, spread_bound) in
        [(0.1, 24.83, 45, 0.015, 0.07), (0.3, 102.90, 26, 0.015, 0.17), (0.4, 217.89, 22, 0.015, 0.22)]
    {
        let radius = (phi / PI).sqrt();
        let f: Vec<f64> = cell_offsets()
            .into_iter()
            .map(|o| {
                let r = run_array_at::<D2>(n, radius, 2.0, o);
                assert!((r.force_lambda / r.force_balance - 1.0).abs() < 1e-3);
                r.force_balance / r.u_sup
            })
            .collect();
        let mean = f.iter().sum::<f64>() / f.len() as f64;
        let spread = (f.iter().cloned().fold(f64::MIN, f64::max) - f.iter().cloned().fold(f64::MAX, f64::min)) / reference;
        let d_over_h = 2.0 * radius * n as f64;
        eprintln!(
            "square phi={phi} n={n} (d = {d_over_h:.1} h): F/(mu U) mean over 8 positions {mean:.3} (S&A {reference}, err {:+.2}%), spread {:.1}% of ref; per position {:?}",
            (mean / reference - 1.0) * 100.0,
            spread * 100.0,
            f.iter().map(|x| (x * 1000.0).round() / 1000.0).collect::<Vec<_>>()
        );
        results.push((phi, mean, reference, tol, spread, spread_bound));
    }
    for (phi, mean, reference, tol, spread, bound) in results {
        assert!((mean / reference - 1.0).abs() < tol, "phi {phi}: {mean} vs {reference}");
        assert!(spread < bound, "phi {phi}: spread {spread}");
    }
}

/// Measurement only (ignored by default; run with `--ignored --nocapture`): K at several
/// resolutions and volume fractions, for the report. Measured (ν Δt/h² = 2, retraction 0.2 h):
/// φ = 0.064: K = 2.8031 (d = 11.9 h, −0.2 %), 2.8019 (15.9 h, −0.3 %);
/// φ = 0.216: 7.326 (11.9 h, −1.6 %), 7.130 (16.4 h, −4.2 %);
/// φ = 0.45: 26.34 (15.2 h, −6.3 %; gap between neighbours 0.8 h).
#[test]
#[ignore]
fn sphere_array_refinement_table() {
    for (phi, reference) in [(0.064, 2.810), (0.216, 7.442), (0.45, 28.1)] {
        for n in [16, 24, 32] {
            let (k, r) = sphere_k(n, phi, 2.0);
            let d_over_h = (6.0 * phi / PI).cbrt() * n as f64;
            eprintln!(
                "SC phi={phi} n={n} d/h={d_over_h:.1}: K = {k:.4} vs {reference} ({:+.2}%), steps {}",
                (k / reference - 1.0) * 100.0,
                r.steps
            );
        }
    }
}

/// Exploration (ignored): `DLM_EXPLORE="dim n phi courant_visc"`, prints the drag.
#[test]
#[ignore]
fn explore_array() {
    let spec = std::env::var("DLM_EXPLORE").unwrap_or_else(|_| "3 16 0.064 0.5".into());
    let v: Vec<f64> = spec.split_whitespace().map(|x| x.parse().unwrap()).collect();
    let (n, phi, cv) = (v[1] as usize, v[2], v[3]);
    if v[0] == 3.0 {
        let (k, r) = sphere_k(n, phi, cv);
        eprintln!("SC n={n} phi={phi} cv={cv}: K = {k:.4}, steps {}", r.steps);
    } else {
        let (f, r) = cylinder_f(n, phi, cv);
        eprintln!("square n={n} phi={phi} cv={cv}: F/muU = {f:.4}, steps {}", r.steps);
    }
}

/// Exploration (ignored): `DLM_EXPLORE="dim n phi"` prints the drag at each of the 8 sub-cell
/// positions of [`cell_offsets`] and their mean (K for spheres, F/(μU) for cylinders). Other
/// footprint settings: `scripts/surface-arrays … --positions 8 --set particles.retraction=…`.
#[test]
#[ignore]
fn explore_array_positions() {
    let spec = std::env::var("DLM_EXPLORE").unwrap_or_else(|_| "2 26 0.3".into());
    let v: Vec<f64> = spec.split_whitespace().map(|x| x.parse().unwrap()).collect();
    let (dim, n, phi) = (v[0] as usize, v[1] as usize, v[2]);
    let radius = if dim == 3 { 0.5 * (6.0 * phi / PI).cbrt() } else { (phi / PI).sqrt() };
    let vals: Vec<f64> = cell_offsets()
        .into_iter()
        .map(|o| {
            if dim == 3 {
                let r = run_array_at::<D3>(n, radius, 2.0, o);
                r.force_balance / (6.0 * PI * radius * r.u_sup)
            } else {
                let r = run_array_at::<D2>(n, radius, 2.0, o);
                r.force_balance / r.u_sup
            }
        })
        .collect();
    let mean = vals.iter().sum::<f64>() / vals.len() as f64;
    eprintln!(
        "EXPLORE dim={dim} n={n} phi={phi} d/h={:.2}: mean {mean:.5}; per position {:?}",
        2.0 * radius * n as f64,
        vals.iter().map(|x| (x * 1e4).round() / 1e4).collect::<Vec<_>>()
    );
}

/// Drag of a fixed body at the 8 sub-cell positions of [`cell_offsets`] with the sharp-interface
/// surface, and its (mean, spread (max − min)/reference, largest |error| of one position).
fn interpolated_positions<D: Dim>(n: usize, radius: f64, reference: f64) -> (Vec<f64>, f64, f64, f64) {
    let drag: Vec<f64> = cell_offsets()
        .into_iter()
        .map(|o| {
            let r = run_array_with::<D>(n, radius, 2.0, o, SurfaceTreatment::Interpolated);
            assert!((r.force_lambda / r.force_balance - 1.0).abs() < 1e-3);
            let f = r.force_balance / r.u_sup;
            if D::N == 3 { f / (6.0 * PI * radius) } else { f }
        })
        .collect();
    let mean = drag.iter().sum::<f64>() / drag.len() as f64;
    let (lo, hi) = drag.iter().fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let worst = drag.iter().map(|v| (v / reference - 1.0).abs()).fold(0.0, f64::max);
    (drag, mean, (hi - lo) / reference, worst)
}

/// Report the 8-position drag of [`interpolated_positions`] and assert the 3 % at every
/// position and the given bound on the spread.
fn check_every_position(label: &str, drag: &[f64], mean: f64, spread: f64, worst: f64, reference: f64, spread_bound: f64) {
    eprintln!(
        "interpolated {label}: mean {mean:.4} (reference {reference}, {:+.2} %), spread {:.2} %, worst {:.2} %; {:?}",
        (mean / reference - 1.0) * 100.0,
        spread * 100.0,
        worst * 100.0,
        drag.iter().map(|x| (x * 1e4).round() / 1e4).collect::<Vec<_>>()
    );
    assert!(worst < 0.03, "{label}: a position is {:.2} % off", worst * 100.0);
    assert!(spread < spread_bound, "{label}: spread {spread}");
}

/// Sharp-interface surface (`particles.boundary = "interpolated"`: rigid inside, quadratic
/// interpolation on the first faces outside; `footprint::interpolated_faces`): the steady drag
/// of a fixed body no longer depends on where it sits in its cell, so *every* position meets the
/// Sangani & Acrivos values, not only the mean. Measured at d ≈ 16 h (8 positions):
///
/// | φ | n | mean | spread | worst position | volume fraction: mean, spread |
/// |---|---|---|---|---|---|
/// | 0.1 | 45 | +0.26 % | 0.2 % | +0.3 % | +0.01 %, 4.7 % |
/// | 0.3 | 26 | +0.57 % | 0.7 % | +0.9 % | +0.37 %, 14.4 % |
/// | 0.4 | 22 | +1.07 % | 2.6 % | +1.9 % | −0.51 %, 18.4 % |
///
/// Tolerance per position: the 3 % (the volume fraction misses it at single positions by
/// up to 9.9 %). Spread bounds: 0.5, 1.5 and 4 % (about 1.5 × measured).
#[test]
fn interpolated_surface_cylinder_arrays_every_position() {
    for (phi, reference, n, spread_bound) in [(0.1, 24.83, 45, 0.005), (0.3, 102.90, 26, 0.015), (0.4, 217.89, 22, 0.04)] {
        let (drag, mean, spread, worst) = interpolated_positions::<D2>(n, (phi / PI).sqrt(), reference);
        check_every_position(&format!("square phi={phi} n={n}"), &drag, mean, spread, worst, reference, spread_bound);
    }
}

/// Convergence under refinement without stair-step noise (issue 3), sharp-interface surface,
/// square cylinder array φ = 0.3 at d = 8, 16, 32 h (n = 13, 26, 52). Measured 8-position mean
/// errors against Sangani & Acrivos +2.69, +0.57, +0.16 % (observed order 2.2 and 1.8), spreads
/// 3.9, 0.72, 0.16 %. Asserted: the error falls at each refinement with an observed order above
/// 1.5 (second order with margin; the volume fraction is first order at best), and the spread at
/// d = 32 h is below 0.5 %.
#[test]
fn interpolated_surface_converges_at_second_order() {
    let (phi, reference) = (0.3, 102.90);
    let radius = (phi / PI).sqrt();
    let levels: Vec<(usize, f64, f64)> = [13, 26, 52]
        .into_iter()
        .map(|n| {
            let (_, mean, spread, _) = interpolated_positions::<D2>(n, radius, reference);
            eprintln!("interpolated square phi=0.3 n={n}: error {:+.3} %, spread {:.2} %", (mean / reference - 1.0) * 100.0, spread * 100.0);
            (n, (mean / reference - 1.0).abs(), spread)
        })
        .collect();
    for w in levels.windows(2) {
        let order = (w[0].1 / w[1].1).log2();
        eprintln!("n {} -> {}: observed order {order:.2}", w[0].0, w[1].0);
        assert!(order > 1.5, "order {order} between n = {} and {}", w[0].0, w[1].0);
    }
    assert!(levels[2].2 < 0.005, "spread at n = 52: {}", levels[2].2);
}

/// The sharp-interface surface on the simple cubic sphere array (Zick & Homsy, φ = 0.216,
/// K = 7.442) at d = 16.4 h: measured mean +0.62 %, spread 0.24 %, worst position +0.77 %
/// (volume fraction: mean +2.4 %, spread 2.5 %). Every position within the 3 % target and the
/// spread below 1 %. (At φ = 0.45 the gap between neighbours is 0.88 h at this resolution and the
/// sharp interface gives +8.5 %, +3.1 % at d = 22.8 h; docs/accuracy.md.)
#[test]
fn interpolated_surface_sphere_array_every_position() {
    let (phi, reference, n) = (0.216, 7.442, 22);
    let (drag, mean, spread, worst) = interpolated_positions::<D3>(n, 0.5 * (6.0 * phi / PI).cbrt(), reference);
    check_every_position(&format!("SC phi={phi} n={n}"), &drag, mean, spread, worst, reference, 0.01);
}
