//! One sphere settling in a closed box: ten Cate et al., Phys. Fluids 14 (2002) 4012, case E1
//! (docs/references.md): box 100 × 100 × 160 mm, d = 15 mm, ρp = 1120 kg/m³, ρf = 970 kg/m³,
//! μ = 0.373 Pa s, g = 9.81 m/s², released from rest with its centre 127.5 mm above the bottom.
//! The largest speed reached in the box is 0.0360 m/s (secondary: their Table 2 gives u_max/u∞ =
//! 0.947, with u∞ = 0.038 m/s from their Table 1; docs/accuracy.md, "The reference speeds").
//!
//! The shipped scene `scenes/ten-cate-e1.toml` (15 cells per diameter), run as `dlm run` runs it,
//! at reduced resolution: h = 2.5 mm, i.e. d = 6 h.
//! The trajectory is checked against the paper's Figure 5a (points digitised by the SedFoam
//! developers, tests/data/ten-cate-2002-fig5-e1.csv, with their provenance and limits).

use dlm_core::D3;
use dlm_core::scene;
use dlm_core::sim::Simulation;
use std::path::Path;

/// Largest settling speed of E1 at d = 6 h against the measured 0.0360 m/s. Tolerance 4 %.
/// With the default marker surface: measured −3.83 % (0.03462 m/s; 0.35 % above Figure 5a's
/// plateau 0.0345, docs/surface-study.md) and gap/d −0.017 to −0.131 d off Figure 5a. The rest of
/// this comment is the volume fraction's (`boundary = "volume-fraction"`): measured +2.83 % with
/// its 3D default retraction 0.175 h; +2.2 % with 0.15 h and +4.7 % with 0.2 h: at six
/// cells per diameter the drag of a fixed sphere is uncertain by a few percent (the array
/// φ = 0.064 at d = 6 h: mean error +2.2 %, spread 6.9 % over 8 sub-cell positions,
/// docs/accuracy.md), the Stokes-regime speed (Re = 1.5) scales inversely with the drag, and
/// the reference is secondary (Table 2 ratio times the rounded u∞). The run stops at t = 1.6 s,
/// when the speed has levelled off (the bottom approach that lowers it to 0.95 u∞ in the
/// experiment comes later, gap still ~4 d); the test also checks that the sphere has not
/// touched the bottom and that the 0.05 s moving average of the speed has a single maximum (up to
/// 0.5 % of u_max): no oscillation. The raw speed jitters by up to ~3 % from step to step at this
/// resolution (faces entering and leaving the footprint): reported, not hidden. Its size matches
/// the position dependence of the steady drag: a fixed sphere (array φ = 0.064) at d = 6 h has a
/// drag that varies by 6.7 % over 8 sub-cell positions (particles module doc), and the
/// Stokes-regime speed varies inversely, so ±3 % is expected; the moving average is the honest
/// report of the speed at this resolution. The +2.83 % is that of this test's Δt = 5 ms, in
/// which the sphere moves 0.072 h per step; at 1.25 ms the largest speed was 0.03524 m/s,
/// −2.1 % (with 0.15 h; the default surface's speed depends on U Δt/h, particles module doc).
#[test]
fn ten_cate_e1_max_settling_speed() {
    // The shipped scene through the `dlm run` path (scene pass, `Simulation::run`), reduced:
    // h = 2.5 mm (d = 6 h), Δt = 5 ms, to t = 1.6 s. Its contacts and lubrication film act only
    // below a gap of one cell; the gap stays above 4 d.
    let h = 0.0025;
    let dt = 0.005;
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/ten-cate-e1.toml");
    let sets = [format!("grid.h={h}"), format!("time.dt={dt}"), "time.until=1.6".to_string(), "output={ every_steps = 1 }".to_string()];
    let params = scene::load(Path::new(scene), &sets).unwrap();
    let mut sim = Simulation::<D3>::build(params).unwrap();
    let out = tempfile::tempdir().unwrap();
    let mut speeds = Vec::new();
    let mut track = vec![(0.0, sim.particles.as_ref().unwrap().particles[0].position[2])];
    sim.run(out.path(), None, None, false, |s, info| {
        if info.is_some() {
            let p = &s.particles.as_ref().unwrap().particles[0];
            speeds.push(-p.velocity[2]);
            track.push((s.fluid.time, p.position[2]));
        }
        Ok(())
    })
    .unwrap();
    let t = sim.fluid.time;
    assert!((t - 1.6).abs() < 1e-9, "the run ended at t = {t}");
    let sys = sim.particles.as_ref().unwrap();
    let raw_max = speeds.iter().cloned().fold(f64::MIN, f64::max);
    // The speed carries a step-to-step jitter of ~1-3 % at d = 6 h (faces entering and leaving the
    // footprint); u_max is taken from the 10-step (0.05 s) moving average.
    let smooth: Vec<f64> = speeds.windows(10).map(|w| w.iter().sum::<f64>() / 10.0).collect();
    let (imax, vmax) = smooth.iter().cloned().enumerate().fold((0, f64::MIN), |a, (i, v)| if v > a.1 { (i, v) } else { a });
    let z = sys.particles[0].position[2];
    eprintln!(
        "ten Cate E1, d = 6h: u_max = {vmax:.5} m/s (smoothed; raw {raw_max:.5}) at t = {:.3} s (measured 0.0360, {:+.2}%; u_inf 0.038), final z = {z:.4}, final u = {:.5}",
        (imax + 10) as f64 * dt,
        (vmax / 0.0360 - 1.0) * 100.0,
        speeds.last().unwrap()
    );
    assert!((vmax / 0.0360 - 1.0).abs() < 0.04, "u_max = {vmax}");
    assert!(z > 0.0075 + h);
    // No oscillation: step-to-step drops before the maximum and rises after it stay small.
    let drop = smooth[..=imax].windows(2).map(|w| w[0] - w[1]).fold(0.0, f64::max) / vmax;
    let rise = smooth[imax..].windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max) / vmax;
    let jitter = speeds.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max) / vmax;
    eprintln!("  raw step-to-step jitter up to {jitter:.2e} of u_max");
    eprintln!("  worst drop before max {drop:.2e}, worst rise after {rise:.2e} (relative to u_max)");
    assert!(drop < JITTER && rise < JITTER, "{drop} {rise}");

    // The trajectory against the paper's Figure 5a (gap/d against t, digitised points in
    // tests/data): the gap at every digitised time up to the end of the run.
    let d = 0.015;
    let gap_at = |tq: f64| {
        let k = track.partition_point(|p| p.0 < tq).clamp(1, track.len() - 1);
        let ((t0, z0), (t1, z1)) = (track[k - 1], track[k]);
        (z0 + (z1 - z0) * (tq - t0) / (t1 - t0) - 0.0075) / d
    };
    let mut worst: f64 = 0.0;
    for (tq, gap_exp) in fig5("gap_over_d").into_iter().filter(|p| p.0 <= t) {
        let ours = gap_at(tq);
        eprintln!("  t = {tq:.3} s: gap/d {ours:.3} (Fig. 5a {gap_exp:.3}, {:+.3})", ours - gap_exp);
        worst = worst.max((ours - gap_exp).abs());
    }
    assert!(worst < GAP_TOL, "trajectory off Fig. 5a by {worst:.3} d");
}

/// Tolerance on gap/d against the digitised Figure 5a, up to t = 1.6 s. The sum of: the
/// digitisation, whose first point reads 8.022 for the true 8.000 and whose gap falls by 2.45 d
/// over 0.59–1.72 s where the digitised velocity of Fig. 5b integrates to 2.79 d (0.05 d
/// scatter between neighbours; tests/data header); and the speed of this resolution: d = 6 h
/// settles ~2 % fast (u_max above), 0.07 d over the ~3.5 d travelled by t = 1.6 s. The scene's
/// 15 cells per diameter run stays within 0.26 d over the same times (docs/accuracy.md).
/// Measured at d = 6 h: −0.085 to −0.34 d with 0.175 h (−0.08 to −0.31 d with 0.15 h): the
/// sphere is ahead of the points throughout, by 0.10 d already at the first point, where the
/// digitised gap exceeds the release gap.
const GAP_TOL: f64 = 0.4;

/// One curve of tests/data/ten-cate-2002-fig5-e1.csv as (t, value) pairs.
fn fig5(curve: &str) -> Vec<(f64, f64)> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ten-cate-2002-fig5-e1.csv");
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("curve"))
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0] == curve).then(|| (f[1].parse().unwrap(), f[2].parse().unwrap()))
        })
        .collect()
}

/// Largest step-to-step change of the smoothed speed against the trend, relative to u_max.
const JITTER: f64 = 5e-3;
