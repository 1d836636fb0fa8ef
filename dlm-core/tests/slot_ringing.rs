//! Slot ringing (docs/seed-fluidization-1204.md, "Slot ringing"): one sphere of the seed's S1
//! (d = 0.635 cm, ρs = 1.14, in water) in the 0.6858 cm slot, 0.002 cm off its mid-plane, on the
//! seed's short-range repulsion (security zone h = 0.06858, ε = 5e-7). Both side walls' zones
//! cover the 0.025 cm clearances, so the sphere rings between them at ω ≈ 2 × 10⁴ rad/s (period
//! ≈ 0.3 ms, |v_x| ≈ 40 cm/s at first), faster than a fluid step. The hydrodynamic force of each
//! fluid step is held constant over the DEM sub-steps; whether it damps or feeds the ringing
//! depends on Δt. The cases:
//! * Δt = 10⁻³, undamped law (the seed's): the fluid damps it (|v_x| falls below 0.75 of its
//!   first value by t = 0.06; measured 37 → 18 cm/s);
//! * Δt = 5.5 × 10⁻⁴, undamped: it grows, until the CFL guard stops the run (measured: step 34) or
//!   |v_x| exceeds its first value;
//! * Δt = 5.5 × 10⁻⁴ with `collisions.damping = 0.1` (a normal dashpot in the zone, the S1
//!   scene's setting): |v_x| < 0.04 cm/s (10⁻³ of the first) over 0.05 ≤ t ≤ 0.0595 (measured
//!   ~1e-6).

use dlm_core::D3;
use dlm_core::scene;
use dlm_core::sim::Simulation;
use std::path::Path;

const SCENE: &str = r#"
[grid]
box = [0.6858, 2.7432, 2.7432]
h = 0.06858
[fluid]
density = 1.0
viscosity = 0.01
gravity = [0.0, 0.0, 0.0]
[boundaries]
default = { type = "wall" }
[time]
dt = 1e-3
until = 0.06
[particles]
radius = 0.3175
density = 1.14
# S1's surface (scenes/seed-fluidization-1204.toml), with which these cases were measured.
boundary = "volume-fraction"
[[particles.list]]
position = [0.3449, 1.3716, 1.3716]
[collisions]
model = "short-range"
security_zone = 0.06858
stiffness = 5e-7
[dem]
dt = 2e-5
"#;

/// Largest |v_x| over t ≤ 0.005 and over 0.05 ≤ t ≤ 0.0595, or None when the run stopped (guard).
fn ringing(dt: f64, damping: Option<f64>) -> (f64, Option<f64>) {
    let mut set = vec![format!("time.dt={dt}")];
    if let Some(z) = damping {
        set.push(format!("collisions.damping={z}"));
    }
    let params = scene::load_str(SCENE, Path::new("slot_ringing.toml"), &set).unwrap();
    let mut sim = Simulation::<D3>::build(params).unwrap();
    let (mut first, mut late) = (0.0f64, 0.0f64);
    while sim.fluid.time < 0.06 - 1e-12 {
        let step = sim.next_dt(Some(0.06));
        if sim.step(step).is_err() {
            return (first, None);
        }
        let vx = sim.particles.as_ref().unwrap().particles[0].velocity[0].abs();
        let t = sim.fluid.time;
        if t <= 0.005 {
            first = first.max(vx);
        }
        // (not the run's last step, shortened to land on t = 0.06: a step of another length
        // kicks the ringing's phase)
        if (0.05..=0.0595).contains(&t) {
            late = late.max(vx);
        }
    }
    (first, Some(late))
}

#[test]
fn undamped_ringing_decays_at_the_seeds_step() {
    let (first, late) = ringing(1e-3, None);
    let late = late.expect("run completes");
    println!("dt 1e-3, undamped: first {first:.3e}, late {late:.3e} cm/s");
    assert!(first > 10.0, "the sphere rings at first ({first} cm/s)");
    assert!(late < 0.75 * first, "late {late} vs first {first}");
}

#[test]
fn undamped_ringing_grows_at_a_shorter_step() {
    let (first, late) = ringing(5.5e-4, None);
    println!("dt 5.5e-4, undamped: first {first:.3e}, late {late:?} cm/s");
    assert!(first > 10.0, "the sphere rings at first ({first} cm/s)");
    if let Some(late) = late {
        assert!(late > first, "expected growth: late {late} vs first {first}");
    }
}

#[test]
fn damped_repulsion_stops_the_ringing() {
    let (first, late) = ringing(5.5e-4, Some(0.1));
    let late = late.expect("run completes");
    println!("dt 5.5e-4, damping 0.1: first {first:.3e}, late {late:.3e} cm/s");
    assert!(late < 0.04, "late |v_x| {late} cm/s");
}
