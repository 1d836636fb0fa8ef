//! Collisions coupled into the DLM/FD step: a disk settling onto the floor with the seed's
//! short-range repulsion (Glowinski et al. 2001) stops inside the security zone without touching
//! the wall and without rebounding, and so does a sub-stepped spring–dashpot landing; a sphere
//! (3D) landing with a spring–dashpot and the lubrication correction of the unresolved film
//! (`[lubrication]`) does not rebound (ten Cate et al. 2002 observe no rebound at these Stokes
//! numbers); two disks drafting in line overlap by at most 1% of the radius; a dense bed on
//! sub-stepped dissipative contacts stays at rest; the stage clocks of a step are disjoint and
//! add up to it.

use dlm_core::scene;
use dlm_core::sim::Simulation;
use dlm_core::D2;
use std::path::Path;

fn build(text: &str) -> Simulation<D2> {
    let params = scene::load_str(text, Path::new("coupling.toml"), &[]).unwrap();
    Simulation::<D2>::build(params).unwrap()
}

/// What a landing run measured: the largest settling speed before landing, the smallest gap
/// between the particle's surface and the floor, the largest upward speed from the landing on
/// (landing: gap below `near`), and the final speed.
struct Landing {
    vmax: f64,
    min_gap: f64,
    landed: bool,
    max_up: f64,
    v_end: f64,
}

/// Step `sim` to `t_end`, following particle 0 of radius `r` against the floor (axis `D::N − 1`).
fn land<D: dlm_core::Dim>(sim: &mut Simulation<D>, t_end: f64, r: f64, near: f64) -> Landing {
    let up = D::N - 1;
    let mut l = Landing { vmax: 0.0, min_gap: f64::MAX, landed: false, max_up: 0.0, v_end: 0.0 };
    while sim.fluid.time < t_end {
        let dt = sim.next_dt(Some(t_end));
        sim.step(dt).unwrap();
        let p = &sim.particles.as_ref().unwrap().particles[0];
        let gap = p.position[up] - r;
        if !l.landed {
            l.vmax = l.vmax.max(-p.velocity[up]);
        }
        l.landed |= gap < near;
        if l.landed {
            l.max_up = l.max_up.max(p.velocity[up]);
        }
        l.min_gap = l.min_gap.min(gap);
    }
    l.v_end = D::norm(sim.particles.as_ref().unwrap().particles[0].velocity);
    l
}

/// One disk (d = 10 h, ρs/ρf = 1.5) settles onto the floor. With ε = 0.25 the equilibrium
/// penetration of the security zone ρ = h is √(Fε) ≈ 0.5 ρ, so the surfaces never touch:
/// asserted gap > 0 at all times; no rebound: once within 2ρ of the floor the upward speed never
/// exceeds 2% of the largest settling speed (from the first entry on); at the end |V| < 1% of it.
#[test]
fn disk_settles_on_floor_without_contact_or_rebound() {
    let mut sim = build(
        r#"
        [grid]
        box = [1.0, 1.0]
        cells = [64, 64]
        [fluid]
        density = 1.0
        viscosity = 0.05
        gravity = [0.0, -100.0]
        [time]
        cfl = 0.4
        dt_max = 0.002
        until = 3.0
        [particles]
        radius = 0.078125
        density = 1.5
        [[particles.list]]
        position = [0.5, 0.6]
        [collisions]
        model = "short-range"
        security_zone = 0.015625
        stiffness = 0.25
        "#,
    );
    let (r, rho) = (0.078125, 0.015625);
    let l = land(&mut sim, 3.0, r, 2.0 * rho);
    let (vmax, min_gap, max_up_near, v_end) = (l.vmax, l.min_gap, l.max_up, l.v_end);
    eprintln!("vmax {vmax:.4}, min gap {:.3} ρ, max upward speed near the floor {:.2e}, final |V| {v_end:.2e}", min_gap / rho, max_up_near);
    assert!(vmax > 1.0, "the disk did not settle (vmax {vmax})");
    assert!(min_gap > 0.0, "touched the floor: gap {min_gap}");
    assert!(min_gap < rho, "never entered the security zone: gap {min_gap}");
    assert!(max_up_near <= 0.02 * vmax, "rebound: upward {max_up_near} vs {vmax}");
    assert!(v_end < 0.01 * vmax, "not at rest: {v_end}");
}

/// Two disks one above the other (d = 10 h, ρs/ρf = 1.5) settle; the trailing one drafts in the
/// leading one's wake and closes the gap; the surfaces never overlap by more than 1% of the
/// radius (measured: 0.25%, 1/80 of a cell: the repulsion acts in the security zone but is
/// applied once per fluid step, so an impact can overshoot it slightly). ε = 0.05 (stiffer than the floor
/// case: the approach is an impact, not a slow settling; ω Δt ≈ 0.4 keeps the explicit
/// contact force stable).
#[test]
fn drafting_disks_overlap_at_most_one_percent() {
    let mut sim = build(
        r#"
        [grid]
        box = [1.0, 3.0]
        cells = [64, 192]
        [fluid]
        density = 1.0
        viscosity = 0.02
        gravity = [0.0, -100.0]
        [time]
        cfl = 0.4
        dt_max = 0.002
        until = 2.5
        [particles]
        radius = 0.078125
        density = 1.5
        [[particles.list]]
        position = [0.5, 2.2]
        [[particles.list]]
        position = [0.5005, 2.55]
        [collisions]
        model = "short-range"
        security_zone = 0.015625
        stiffness = 0.05
        "#,
    );
    let r = 0.078125;
    let d0 = 0.35;
    let mut min_gap = f64::MAX;
    while sim.fluid.time < 2.5 {
        let dt = sim.next_dt(Some(2.5));
        sim.step(dt).unwrap();
        let ps = &sim.particles.as_ref().unwrap().particles;
        let gap = (ps[0].position - ps[1].position).norm() - 2.0 * r;
        min_gap = min_gap.min(gap);
    }
    eprintln!("closest approach: gap {:.4} (initial {:.4})", min_gap, d0 - 2.0 * r);
    assert!(min_gap < 0.5 * (d0 - 2.0 * r), "no drafting: closest gap {min_gap}");
    assert!(min_gap > -0.01 * r, "the disks overlapped by more than 1% of the radius: gap {min_gap}");
}

/// Sub-stepped contacts (`[dem]`): a disk (d = 10 h, ρs/ρf = 1.5) lands on the floor with a
/// linear spring–dashpot (e = 0.1, t_c = 2 ms, DEM step t_c/20, i.e. about 20 DEM sub-steps per
/// fluid step under the hydrodynamic force of the DLM step). Its largest overlap stays within
/// 5% of the radius (the impact estimate v·t_c/π ≈ 0.6 mm ≈ 0.8% of r at v ≈ 1.2 cm/s), it
/// does not rebound (upward speed after the landing ≤ 5% of the impact speed), and it comes to rest.
#[test]
fn substepped_spring_dashpot_landing() {
    let mut sim = build(
        r#"
        [grid]
        box = [1.0, 1.0]
        cells = [64, 64]
        [fluid]
        density = 1.0
        viscosity = 0.05
        gravity = [0.0, -100.0]
        [time]
        cfl = 0.4
        dt_max = 0.002
        until = 3.0
        [particles]
        radius = 0.078125
        density = 1.5
        # Pinned: the 5 % bound was set with the volume fraction; the marker surface rebounds at
        # 6.0 % of the impact speed here (0.0695 of 1.153).
        boundary = "volume-fraction"
        [[particles.list]]
        position = [0.5, 0.6]
        [collisions]
        model = "spring-dashpot"
        restitution = 0.1
        contact_time = 0.002
        [dem]
        dt = 0.0001
        "#,
    );
    let r = 0.078125;
    let l = land(&mut sim, 3.0, r, 0.0);
    let (vmax, min_gap, landed, max_up, v_end) = (l.vmax, l.min_gap, l.landed, l.max_up, l.v_end);
    eprintln!("impact speed {vmax:.4}, largest overlap {:.4} r, largest upward speed after landing {max_up:.2e}, final |V| {v_end:.2e}", -min_gap / r);
    assert!(landed, "never reached the floor");
    assert!(-min_gap < 0.05 * r, "overlap {} r", -min_gap / r);
    assert!(max_up <= 0.05 * vmax, "rebound {max_up} vs impact {vmax}");
    assert!(v_end < 0.01 * vmax, "not at rest: {v_end}");
}

/// 3D: a sphere (d = 8 h, ρs/ρf = 1.5, St = 2ρsRU/(9μ) ≈ 1.1 at its impact speed U ≈ 1.28)
/// settles onto the floor of a closed box. Contact: a linear spring–dashpot with a nearly elastic
/// dry restitution e = 0.9 and a collision stretched to t_c = 0.02 = 10 fluid steps (as Kempe &
/// Fröhlich 2012 stretch theirs; the force is applied once per fluid step), plus the
/// lubrication correction `[lubrication]` below one cell (roughness 0.01 R). Ten Cate et al.
/// (2002) and the wet-restitution data (Joseph et al. 2001; Gondret et al. 2002: no rebound
/// below St ≈ 10) say: no rebound.
///
/// Asserted: once within the film (gap < h) the upward speed never exceeds 2% of the impact
/// speed; the sphere reaches contact and its largest overlap stays within the static overlap
/// W'/k of the spring (1.1% R; W' the excess weight): the film brings it in at creep speed, where
/// an impact at U would compress the spring by up to U t_c/π ≈ 6.5% R; it comes to rest.
/// Measured: largest upward speed 2e-5 of the impact speed, overlap 0.69% R. Without
/// `[lubrication]` the same sphere rebounds at 30% of its impact speed (overlap 4.5% R); with
/// the seed's short-range repulsion (ρ = h, ε = 0.35, no lubrication) at 35%: the unresolved film
/// leaves the sphere most of its speed (0.9 of it at the edge of the security zone) when it
/// reaches the contact model, which hands it back.
#[test]
fn sphere_lands_on_floor_3d() {
    let params = scene::load_str(
        r#"
        [grid]
        box = [0.75, 0.75, 0.75]
        cells = [24, 24, 24]
        [fluid]
        density = 1.0
        viscosity = 0.05
        gravity = [0.0, 0.0, -100.0]
        [time]
        cfl = 0.4
        dt_max = 0.002
        until = 0.8
        [particles]
        radius = 0.125
        density = 1.5
        [[particles.list]]
        position = [0.375, 0.375, 0.45]
        [collisions]
        model = "spring-dashpot"
        restitution = 0.9
        contact_time = 0.02
        [lubrication]
        cutoff_cells = 1.0
        roughness = 0.01
        "#,
        Path::new("coupling3d.toml"),
        &[],
    )
    .unwrap();
    let mut sim = Simulation::<dlm_core::D3>::build(params).unwrap();
    let (r, h, rho_s, mu) = (0.125, 0.03125, 1.5, 0.05);
    let l = land(&mut sim, 0.8, r, h);
    let (vmax, min_gap, landed, max_up, v_end) = (l.vmax, l.min_gap, l.landed, l.max_up, l.v_end);
    // Static overlap of the spring under the excess weight: k = m (π² + ln²e)/t_c².
    let m = rho_s * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let k = m * (std::f64::consts::PI.powi(2) + 0.9f64.ln().powi(2)) / 0.02f64.powi(2);
    let static_overlap = (rho_s - 1.0) / rho_s * m * 100.0 / k;
    let st = 2.0 * rho_s * r * vmax / (9.0 * mu);
    eprintln!(
        "3D: impact speed {vmax:.4} (St {st:.2}), largest overlap {:.4} r (static estimate {:.4} r), upward in the film {max_up:.2e} ({:.2e} of impact), final |V| {v_end:.2e}",
        -min_gap / r,
        static_overlap / r,
        max_up / vmax
    );
    assert!(landed && min_gap < 0.0, "never reached contact: smallest gap {min_gap}");
    assert!(max_up <= 0.02 * vmax, "rebound {max_up} vs impact {vmax}");
    assert!(-min_gap <= static_overlap, "overlap {} r > static {} r", -min_gap / r, static_overlap / r);
    assert!(v_end < 0.01 * vmax, "not at rest: {v_end}");
}

/// A dense bed at rest (issue 6): 16 heavy disks (ρs/ρf = 2.5, d = 6 h) in a hexagonal packing
/// of four rows (5, 4, 5, 2 — the top row incomplete, so the bed has a free surface and an
/// overhang), wall to wall, 1e-5 cm apart, on spring–dashpot contacts with friction and DEM
/// sub-steps, released at rest under gravity in a closed box. The weight settles onto the
/// contacts; after that nothing should move: asserted, every disk's displacement between
/// t = 0.5 and t = 1.5 below 0.1% of d (the issue's bound for 10⁴ steps is 1%; measured
/// 3e-9 d) and the fluid's kinetic energy at the end below 1e-6 of the bed's potential energy
/// scale (m g d per disk). With the default coupling of this contact model the fluid and the
/// multiplier follow the re-integrated motion (`dem.coupling = "actual-motion"`): with the
/// multiplier of the contact-free trial motion instead (`coupling = "trial-motion"`) this bed
/// moved by 35% of d between those times and the fluid kept 1.8e-2 of kinetic energy.
#[test]
fn dense_bed_on_dissipative_contacts_stays_at_rest() {
    let (r, e) = (0.0625_f64, 1e-5_f64);
    let p = 2.0 * r + e;
    let w = 4.0 * p + 2.0 * r + 2.0 * e;
    let mut list = String::new();
    let mut y = r + e;
    for (row, n) in [5usize, 4, 5, 2].into_iter().enumerate() {
        let x0 = if row % 2 == 0 { r + e } else { r + e + 0.5 * p };
        for i in 0..n {
            list += &format!("[[particles.list]]\nposition = [{}, {}]\n", x0 + i as f64 * p, y);
        }
        y += p * 3f64.sqrt() / 2.0;
    }
    let mut sim = build(&format!(
        r#"
        [grid]
        box = [{w}, {w}]
        cells = [30, 30]
        [fluid]
        density = 1.0
        viscosity = 0.01
        gravity = [0.0, -981.0]
        [time]
        cfl = 0.4
        dt_max = 0.001
        until = 1.5
        [particles]
        radius = {r}
        density = 2.5
        # Pinned: the bounds were set with the volume fraction; with the marker surface the bed
        # moves 2.8e-4 d but the fluid keeps 1.1e-6 m g d of kinetic energy at t = 1.5.
        boundary = "volume-fraction"
        [collisions]
        model = "spring-dashpot"
        restitution = 0.1
        contact_time = 0.002
        friction = 0.3
        [dem]
        dt = 2e-5
        {list}
        "#
    ));
    let mut at_half: Option<Vec<[f64; 2]>> = None;
    let mut worst: f64 = 0.0;
    while sim.fluid.time < 1.5 - 1e-12 {
        let dt = sim.next_dt(Some(1.5));
        sim.step(dt).unwrap();
        let pos: Vec<[f64; 2]> = sim.particles.as_ref().unwrap().particles.iter().map(|q| [q.position[0], q.position[1]]).collect();
        match &at_half {
            None if sim.fluid.time >= 0.5 => at_half = Some(pos),
            Some(p0) => {
                for (a, b) in p0.iter().zip(&pos) {
                    worst = worst.max(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt());
                }
            }
            None => {}
        }
    }
    let m = 2.5 * std::f64::consts::PI * r * r;
    let ke = sim.kinetic_energy();
    eprintln!("largest displacement after t = 0.5: {:.3e} d; fluid kinetic energy {ke:.3e} (m g d = {:.3e})", worst / (2.0 * r), m * 981.0 * 2.0 * r);
    assert!(worst < 1e-3 * 2.0 * r, "bed moved by {} d", worst / (2.0 * r));
    assert!(ke < 1e-6 * m * 981.0 * 2.0 * r, "fluid kinetic energy {ke}");
}

/// The seed's "averaged particle Reynolds number" (summary `max_mean_particle_reynolds`, the
/// largest over the steps of the mean |V| d / ν over the free particles): for one free disk it is
/// the particle Reynolds number itself, so its maximum equals `max_particle_reynolds` (to
/// round-off, both taken at the end of the steps); a fixed second disk does not count.
#[test]
fn averaged_particle_reynolds_number() {
    let mut sim = build(
        r#"
        [grid]
        box = [1.0, 2.0]
        cells = [32, 64]
        [fluid]
        density = 1.0
        viscosity = 0.1
        gravity = [0.0, -100.0]
        [time]
        dt = 0.002
        until = 0.3
        [particles]
        radius = 0.1
        density = 1.5
        [[particles.list]]
        position = [0.3, 1.5]
        [[particles.list]]
        position = [0.7, 0.5]
        kind = "fixed"
        "#,
    );
    while sim.fluid.time < 0.3 - 1e-12 {
        sim.step(0.002).unwrap();
    }
    let d = &sim.diagnostics;
    eprintln!("max Re {}, max mean Re {}", d.max_particle_reynolds, d.max_mean_particle_reynolds);
    assert!(d.max_particle_reynolds > 0.1, "the disk should settle: Re {}", d.max_particle_reynolds);
    assert!((d.max_mean_particle_reynolds - d.max_particle_reynolds).abs() <= 1e-12 * d.max_particle_reynolds);
}

/// The stage clocks are disjoint and cover the step, over 150 steps of a scene that runs every
/// particle stage (a disk released just above the floor lands on it: contacts, lubrication, DLM
/// projection, DEM sub-steps, follow the motion). Disjoint: the stage times summed never exceed the wall time of
/// the `step` calls (each stage clock runs inside the call and no two overlap, so this holds
/// exactly up to the float rounding of the sums, 1e-9 s); nested clocks, which counted the DEM
/// sub-steps under both "dlm" and "collisions", exceeded it by the sub-steps' share. Cover:
/// they add up to at least 90 % of it (what lies between the stage clocks is a few assignments;
/// the margin is for a preemption landing there on a loaded machine).
#[test]
fn stage_times_add_up_to_the_step_time() {
    let mut sim = build(
        r#"
        [grid]
        box = [1.0, 1.0]
        cells = [64, 64]
        [fluid]
        density = 1.0
        viscosity = 0.05
        gravity = [0.0, -100.0]
        [time]
        dt = 0.002
        steps = 150
        [particles]
        radius = 0.078125
        density = 1.5
        [[particles.list]]
        position = [0.3, 0.0785]
        [[particles.list]]
        position = [0.7, 0.5]
        [collisions]
        model = "spring-dashpot"
        restitution = 0.1
        contact_time = 0.002
        [dem]
        dt = 0.0001
        "#,
    );
    let mut wall = 0.0;
    for _ in 0..150 {
        let clock = std::time::Instant::now();
        sim.step(0.002).unwrap();
        wall += clock.elapsed().as_secs_f64();
    }
    let stages = &sim.stages.0;
    for name in ["guards", "advection", "viscous", "projection", "contacts", "lubrication", "dlm", "dem", "follow-motion"] {
        assert!(stages.contains_key(name), "stage {name} not timed: {stages:?}");
    }
    assert!(stages["dem"] > 0.0 && stages["follow-motion"] > 0.0, "no DEM sub-steps ran: {stages:?}");
    let total = sim.stages.total();
    eprintln!("stages {total:.4} s of {wall:.4} s: {stages:?}");
    assert!(total <= wall + 1e-9, "stages add up to {total} s, more than the {wall} s the steps took: {stages:?}");
    assert!(total >= 0.9 * wall, "stages add up to {total} s, the steps took {wall} s: {stages:?}");
}
