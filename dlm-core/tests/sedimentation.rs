//! The reduced seed S2 (issue 7): 400 disks (20 × 20 at the seed's pitch and density) sedimenting
//! in a 2 × 6 cm cavity at h = 1/96, `scenes/seed-sedimentation-400.toml`, run to t = 0.6 (the
//! onset of the fingers in the seed's Figure 4).
//!
//! Checked: every step passes the guards (no non-finite value, no CFL violation, no disk leaving
//! the box; the run would stop otherwise); with the seed's short-range repulsion the disk surfaces
//! never touch (overlap 0: the model's bound is that the security zone is never crossed); and the
//! Rayleigh–Taylor instability develops: the suspension's lower front, flat at t = 0 but for the
//! lattice's jitter, is deformed
//! into fingers whose amplitude (spread of the front across the interior columns, away from the
//! side-wall layers) grows from step to step of the record and exceeds two diameters by t = 0.6
//! (the seed shows fingers several diameters long at t = 0.4–0.6 in the 8 cm cavity). The
//! scene's lattice is jittered by up to 5 % of the pitch, which seeds the instability (its
//! comments: without it the front reaches 0.84 d at t = 0.6 on the marker surface).

use dlm_core::D2;
use dlm_core::scene;
use dlm_core::sim::Simulation;
use std::path::Path;

/// Amplitude of the suspension's lower front: the lowest disk in each 0.2 cm column, spread
/// (max − min) over the interior columns (the two next to the walls are left out).
fn front_amplitude(sim: &Simulation<D2>) -> f64 {
    let p = sim.particles.as_ref().unwrap();
    let mut low = [f64::INFINITY; 10];
    for q in &p.particles {
        let b = ((q.position[0] / 0.2) as usize).min(9);
        low[b] = low[b].min(q.position[1]);
    }
    let inner = &low[1..9];
    inner.iter().cloned().fold(f64::MIN, f64::max) - inner.iter().cloned().fold(f64::MAX, f64::min)
}

#[test]
fn reduced_s2_fingers_develop() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/seed-sedimentation-400.toml");
    let params = scene::load(&path, &[]).unwrap();
    let mut sim = Simulation::<D2>::build(params).unwrap();
    assert_eq!(sim.particles.as_ref().unwrap().particles.len(), 400);
    let d = 1.0 / 12.0;
    let mut record = vec![front_amplitude(&sim)];
    for k in 1..=3 {
        while sim.fluid.time < 0.2 * k as f64 - 1e-9 {
            let dt = sim.next_dt(Some(0.6));
            sim.step(dt).unwrap_or_else(|e| panic!("step {}: {e}", sim.fluid.step_count));
        }
        record.push(front_amplitude(&sim));
    }
    let re = sim.diagnostics.max_particle_reynolds;
    eprintln!("front amplitude / d at t = 0, 0.2, 0.4, 0.6: {:?}; max Re {re:.2}; max overlap {}", record.iter().map(|a| a / d).collect::<Vec<_>>(), sim.diagnostics.max_overlap_ratio);
    // The jittered lattice's front: within ± 5 % of the pitch (0.1) of the exact lattice's.
    assert!(record[0] <= 2.0 * 0.05 * 0.1 + 1e-12, "the initial front is not the jittered lattice's: {}", record[0] / d);
    assert!(record.windows(2).all(|w| w[1] > w[0]), "the front amplitude does not grow: {record:?}");
    assert!(record[3] > 2.0 * d, "fingers shorter than two diameters at t = 0.6: {}", record[3] / d);
    assert_eq!(sim.diagnostics.max_overlap_ratio, 0.0, "disk surfaces touched");
    // Sanity of the magnitude: an isolated disk's terminal Re at this density ratio is about 10;
    // the seed's whole run reaches 72.6; at t = 0.6 the fastest disks are in the fingers.
    assert!(re > 1.0 && re < 72.64, "max particle Re {re}");
}
