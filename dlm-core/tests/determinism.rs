//! Results do not depend on the thread count: the same run in a 1-thread and a 2-thread rayon
//! pool gives bitwise identical velocity and pressure (every parallel loop writes disjoint
//! outputs, and every reduction that feeds the state runs in a fixed order): fluid-only scenes,
//! and scenes with free particles (Hertz–Mindlin contacts with friction and DEM sub-steps,
//! spring–dashpot contacts with the lubrication correction), in 2D and 3D, where the particles'
//! state is compared bitwise too. The DEM contact loops go parallel only from
//! `dem_collisions::contact_forces::DEFAULT_PARALLEL_MIN` particles (20 000), far beyond these
//! small scenes, so the particle tests lower that threshold to one particle on the sub-stepper:
//! both pools then take the parallel path, and the comparison covers it.

use dlm_core::scene;
use dlm_core::sim::Simulation;
use dlm_core::{D2, D3, Dim};
use std::path::Path;

fn run<D: Dim>(text: &str, threads: usize) -> (Vec<Vec<f64>>, Vec<f64>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let params = scene::load_str(text, Path::new("determinism.toml"), &[]).unwrap();
        let mut sim = Simulation::<D>::build(params).unwrap();
        for _ in 0..20 {
            let dt = sim.next_dt(None);
            sim.step(dt).unwrap();
        }
        (sim.fluid.vel.u[..D::N].to_vec(), sim.fluid.p.clone())
    })
}

fn check<D: Dim>(text: &str) {
    let (u1, p1) = run::<D>(text, 1);
    let (u2, p2) = run::<D>(text, 2);
    for c in 0..D::N {
        assert!(u1[c].iter().zip(&u2[c]).all(|(a, b)| a.to_bits() == b.to_bits()), "component {c} differs");
    }
    assert!(p1.iter().zip(&p2).all(|(a, b)| a.to_bits() == b.to_bits()), "pressure differs");
    assert!(u1[0].iter().any(|v| *v != 0.0), "trivial flow");
}

/// 2D: a vortex in a box with a lid, a parabolic inflow and an outflow.
#[test]
fn one_and_two_threads_agree_bitwise_2d() {
    check::<D2>(
        r#"
        [grid]
        box = [2.0, 1.0]
        cells = [64, 32]
        [fluid]
        density = 1.0
        viscosity = 0.01
        [boundaries]
        default = { type = "wall" }
        x-lo = { type = "inflow", velocity = [1.0, 0.0], profile = "parabolic", ramp = 0.1 }
        x-hi = { type = "outflow" }
        y-hi = { type = "wall", velocity = [0.5, 0.0] }
        [initial]
        type = "vortex"
        center = [1.0, 0.5]
        radius = 0.2
        speed = 1.0
        [time]
        cfl = 0.5
        dt_max = 0.01
        steps = 20
        "#,
    );
}

/// 3D: periodic in x, walls in y, inflow and outflow in z.
#[test]
fn one_and_two_threads_agree_bitwise_3d() {
    check::<D3>(
        r#"
        [grid]
        box = [1.0, 1.0, 2.0]
        cells = [16, 16, 32]
        [fluid]
        density = 1.0
        viscosity = 0.01
        [boundaries]
        default = { type = "wall" }
        x-lo = { type = "periodic" }
        x-hi = { type = "periodic" }
        z-lo = { type = "inflow", velocity = [0.0, 0.0, 1.0], ramp = 0.05 }
        z-hi = { type = "outflow" }
        [initial]
        type = "vortex"
        center = [0.5, 0.5]
        radius = 0.2
        speed = 1.0
        [time]
        cfl = 0.5
        dt_max = 0.01
        steps = 20
        "#,
    );
}

/// 3D with the viscous solves by relaxation (`[solver] viscous = "relaxation"`) on a long z
/// axis (320 planes: 4 chunks on 1 thread, 5 on 2), inflow/outflow in z, walls and a periodic x.
#[test]
fn one_and_two_threads_agree_bitwise_3d_relaxation() {
    check::<D3>(
        r#"
        [grid]
        box = [0.5, 0.5, 20.0]
        cells = [8, 8, 320]
        [fluid]
        density = 1.0
        viscosity = 0.002
        [boundaries]
        default = { type = "wall" }
        x-lo = { type = "periodic" }
        x-hi = { type = "periodic" }
        z-lo = { type = "inflow", velocity = [0.0, 0.0, 1.0], ramp = 0.05 }
        z-hi = { type = "outflow" }
        [initial]
        type = "vortex"
        center = [0.25, 0.25]
        radius = 0.1
        speed = 1.0
        [time]
        cfl = 0.5
        dt_max = 0.01
        steps = 20
        [solver]
        viscous = "relaxation"
        "#,
    );
}

/// The whole state that feeds the next step, as exact text: fluid velocity and pressure by their
/// bits, and every particle's position, velocity, angular velocity and orientation (their `Debug`
/// form prints the shortest decimal that reads back to the same bits); with what the run
/// exercised on the way: the largest overlap / radius, the DEM sub-steps taken and the films of
/// the lubrication correction summed over the steps.
struct ParticleRun {
    state: Vec<String>,
    max_overlap: f64,
    dem_steps: u64,
    films: usize,
}

fn run_particles<D: Dim>(text: &str, threads: usize, steps: usize) -> ParticleRun {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let params = scene::load_str(text, Path::new("determinism.toml"), &[]).unwrap();
        let mut sim = Simulation::<D>::build(params).unwrap();
        if let Some(s) = sim.contacts.as_mut().and_then(|c| c.stepper.as_mut()) {
            s.contacts_mut().set_parallel_min(1);
        }
        let mut films = 0;
        for _ in 0..steps {
            let dt = sim.next_dt(None);
            sim.step(dt).unwrap();
            films += sim.contacts.as_ref().and_then(|c| c.lubrication.as_ref()).map_or(0, |l| l.active);
        }
        let bits = |v: &[f64]| v.iter().map(|x| format!("{:016x}", x.to_bits())).collect::<String>();
        let mut state: Vec<String> = (0..D::N).map(|c| bits(&sim.fluid.vel.u[c])).collect();
        state.push(bits(&sim.fluid.p));
        for p in &sim.particles.as_ref().expect("scene has particles").particles {
            state.push(format!("{} {:?} {:?} {:?} {:?}", p.id, p.position, p.velocity, p.angular_velocity, p.orientation));
        }
        let dem_steps = sim.contacts.as_ref().and_then(|c| c.stepper.as_ref()).map_or(0, |s| s.step_count());
        ParticleRun { state, max_overlap: sim.diagnostics.max_overlap_ratio, dem_steps, films }
    })
}

/// Runs `text` for `steps` steps on 1 and 2 threads and compares the states bitwise; returns the
/// 1-thread run for the caller's checks of what it exercised.
fn check_particles<D: Dim>(text: &str, steps: usize) -> ParticleRun {
    let a = run_particles::<D>(text, 1, steps);
    let b = run_particles::<D>(text, 2, steps);
    assert_eq!(a.state.len(), b.state.len());
    for (k, (x, y)) in a.state.iter().zip(&b.state).enumerate() {
        let what = match k {
            k if k < D::N => format!("velocity component {k}"),
            k if k == D::N => "pressure".to_string(),
            k => format!("particle {}", k - D::N - 1),
        };
        assert!(x == y, "{what} differs between 1 and 2 threads:\n{}\n{}", &x[..x.len().min(400)], &y[..y.len().min(400)]);
    }
    assert_eq!(a.dem_steps, b.dem_steps, "DEM sub-step counts differ");
    assert_eq!(a.films, b.films, "lubrication film counts differ");
    a
}

/// 2D, free disks under gravity with Hertz–Mindlin contacts (tangential history, Coulomb
/// friction) sub-stepped by `[dem]`: a pair closing obliquely (sliding contact, spin), a third
/// disk thrown at the floor, and a 3 × 2 lattice resting a hair apart on it.
#[test]
fn one_and_two_threads_agree_bitwise_2d_particles_hertz_mindlin() {
    let r = check_particles::<D2>(
        r#"
        [grid]
        box = [1.0, 1.0]
        cells = [40, 40]
        [fluid]
        density = 1.0
        viscosity = 0.01
        gravity = [0.0, -981.0]
        [boundaries]
        default = { type = "wall" }
        [time]
        dt = 0.001
        steps = 25
        [particles]
        radius = 0.06
        density = 1.5
        kind = "free"
        [[particles.list]]
        position = [0.3, 0.75]
        velocity = [10.0, 0.0]
        [[particles.list]]
        position = [0.425, 0.78]
        velocity = [-10.0, 0.0]
        [[particles.list]]
        position = [0.8, 0.09]
        velocity = [2.0, -10.0]
        [particles.lattice]
        origin = [0.15, 0.0601]
        spacing = [0.1201, 0.1201]
        count = [3, 2]
        [collisions]
        model = "hertz-mindlin"
        youngs_modulus = 1e6
        poisson_ratio = 0.3
        restitution = 0.5
        friction = 0.4
        [dem]
        dt = 0.0001
        "#,
        25,
    );
    assert!(r.max_overlap > 0.0, "no contact happened");
    assert!(r.dem_steps > 25, "no DEM sub-steps ({})", r.dem_steps);
}

/// 3D, free spheres with Hertz–Mindlin contacts (friction) sub-stepped by `[dem]`: a pair
/// closing obliquely, one thrown at the floor, four resting on it a hair apart; periodic in x.
#[test]
fn one_and_two_threads_agree_bitwise_3d_particles_hertz_mindlin() {
    let r = check_particles::<D3>(
        r#"
        [grid]
        box = [1.0, 1.0, 1.0]
        cells = [20, 20, 20]
        [fluid]
        density = 1.0
        viscosity = 0.01
        gravity = [0.0, 0.0, -981.0]
        [boundaries]
        default = { type = "wall" }
        x-lo = { type = "periodic" }
        x-hi = { type = "periodic" }
        [time]
        dt = 0.001
        steps = 15
        [particles]
        radius = 0.12
        density = 1.5
        kind = "free"
        [[particles.list]]
        position = [0.3, 0.5, 0.7]
        velocity = [10.0, 0.0, 0.0]
        [[particles.list]]
        position = [0.55, 0.53, 0.72]
        velocity = [-10.0, 0.0, 0.0]
        [[particles.list]]
        position = [0.5, 0.8, 0.15]
        velocity = [2.0, 0.0, -10.0]
        [particles.lattice]
        origin = [0.2, 0.2, 0.1201]
        spacing = [0.2402, 0.2402, 1.0]
        count = [2, 2, 1]
        [collisions]
        model = "hertz-mindlin"
        youngs_modulus = 1e7
        poisson_ratio = 0.3
        restitution = 0.5
        friction = 0.4
        [dem]
        dt = 0.0001
        "#,
        15,
    );
    assert!(r.max_overlap > 0.0, "no contact happened");
    assert!(r.dem_steps > 15, "no DEM sub-steps ({})", r.dem_steps);
}

/// 2D, the lubrication correction of the unresolved film: two disks closing head-on and one
/// settling onto the floor, spring–dashpot contacts, films below one cell.
#[test]
fn one_and_two_threads_agree_bitwise_2d_particles_lubrication() {
    let r = check_particles::<D2>(
        r#"
        [grid]
        box = [1.0, 1.0]
        cells = [40, 40]
        [fluid]
        density = 1.0
        viscosity = 0.01
        gravity = [0.0, -981.0]
        [boundaries]
        default = { type = "wall" }
        [time]
        dt = 0.001
        steps = 20
        [particles]
        radius = 0.08
        density = 1.2
        kind = "free"
        # The volume fraction, which keeps a 1 vs 2 threads check here (the other particle cases run
        # the default marker surface); with markers this head-on pair trips the 0.25 R overlap guard
        # at step 2 (0.2515 R).
        boundary = "volume-fraction"
        [[particles.list]]
        position = [0.3, 0.6]
        velocity = [20.0, 0.0]
        [[particles.list]]
        position = [0.5, 0.61]
        velocity = [-20.0, 0.0]
        [[particles.list]]
        position = [0.75, 0.095]
        velocity = [0.0, -20.0]
        [collisions]
        model = "spring-dashpot"
        restitution = 0.9
        contact_time = 0.005
        [lubrication]
        cutoff_cells = 1.0
        roughness = 0.01
        "#,
        20,
    );
    assert!(r.films > 0, "no lubrication film was active");
}

/// 3D, the lubrication correction: two spheres closing head-on and one settling onto the floor,
/// spring–dashpot contacts (the correction excludes `[dem]` sub-steps), films below one cell.
#[test]
fn one_and_two_threads_agree_bitwise_3d_particles_lubrication() {
    let r = check_particles::<D3>(
        r#"
        [grid]
        box = [1.0, 1.0, 1.0]
        cells = [20, 20, 20]
        [fluid]
        density = 1.0
        viscosity = 0.01
        gravity = [0.0, 0.0, -981.0]
        [boundaries]
        default = { type = "wall" }
        [time]
        dt = 0.001
        steps = 15
        [particles]
        radius = 0.12
        density = 1.2
        kind = "free"
        [[particles.list]]
        position = [0.3, 0.5, 0.6]
        velocity = [20.0, 0.0, 0.0]
        [[particles.list]]
        position = [0.57, 0.5, 0.61]
        velocity = [-20.0, 0.0, 0.0]
        [[particles.list]]
        position = [0.7, 0.3, 0.14]
        velocity = [0.0, 0.0, -20.0]
        [collisions]
        model = "spring-dashpot"
        restitution = 0.9
        contact_time = 0.005
        [lubrication]
        cutoff_cells = 1.0
        roughness = 0.01
        "#,
        15,
    );
    assert!(r.films > 0, "no lubrication film was active");
}
