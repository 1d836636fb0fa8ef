//! `dlm foam-case SCENE DIR`: the DPMFoam (unresolved CFD-DEM, OpenFOAM v1912) twin of a 3D
//! scene with particles — same box, fluid, particles (the scene's initial positions, e.g. its
//! `[particles.bed]`), superficial inflow and duration — written by
//! `adapters::foam::write_dpm_case`. No physics here: unit conversion and the mapping of the
//! scene's faces onto the case's patches (sides: walls or cyclic pairs).

use adapters::foam::{DpmCase, DpmDrag, DpmFluid, DpmParticles, TESTED_MATERIAL, write_dpm_case};
use anyhow::{Context, Result, bail};
use dlm_core::grid::FaceBc;
use dlm_core::scene;
use std::path::PathBuf;

/// Units the scene is written in.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Units {
    /// cm, g, s (the seed's scenes).
    Cgs,
    /// m, kg, s.
    Si,
}

/// Which form of DPMFoam's continuity equation.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Ddt {
    /// `steadyState` for a liquid (the fix that keeps a liquid bed from blowing up), Euler for a
    /// gas.
    Auto,
    /// Euler everywhere: v1912's default (a liquid bed blows up; kept to show it).
    Euler,
    /// `ddt(alpha.<phase>) steadyState` whatever the fluid.
    Steady,
}

/// DPMFoam v1912's drag laws.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Drag {
    /// `ErgunWenYuDrag` (Ergun below a fluid fraction of 0.8, Wen & Yu above).
    ErgunWenYu,
    /// `WenYuDrag`.
    WenYu,
    /// `PlessisMasliyahDrag`.
    PlessisMasliyah,
    /// `sphereDrag` (a single sphere's drag, no voidage function).
    Sphere,
}

impl From<Drag> for DpmDrag {
    fn from(d: Drag) -> Self {
        match d {
            Drag::ErgunWenYu => DpmDrag::ErgunWenYu,
            Drag::WenYu => DpmDrag::WenYu,
            Drag::PlessisMasliyah => DpmDrag::PlessisMasliyah,
            Drag::Sphere => DpmDrag::Sphere,
        }
    }
}

#[derive(clap::Args)]
pub struct FoamCaseArgs {
    /// Scene file (TOML; 3D, with particles).
    scene: PathBuf,
    /// Case folder to write (created; files in it are replaced).
    dir: PathBuf,
    /// DPMFoam cells per axis, `NX,NY,NZ` (default: as many as fit with cells ≥ 3 particle
    /// diameters, at least one).
    #[arg(long, value_delimiter = ',')]
    cells: Option<Vec<usize>>,
    /// Units of the scene (the case is SI).
    #[arg(long, value_enum, default_value = "cgs")]
    units: Units,
    /// End time in seconds (default: the scene's `time.until`).
    #[arg(long)]
    until: Option<f64>,
    /// DPMFoam time step in seconds (docs/peers.md's tested liquid set-up: 2e-4).
    #[arg(long, default_value_t = 2e-4)]
    dt: f64,
    /// Seconds between written time folders.
    #[arg(long, default_value_t = 0.1)]
    write_interval: f64,
    /// Continuity form (see docs/peers.md's Addendum).
    #[arg(long, value_enum, default_value = "auto")]
    ddt: Ddt,
    /// DPMFoam's drag law (the tested set-up: ergun-wen-yu).
    #[arg(long, value_enum, default_value = "ergun-wen-yu")]
    drag: Drag,
    /// Override a scene value by its dotted key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// Run `dlm foam-case`.
pub fn run(a: FoamCaseArgs) -> Result<()> {
    let params = scene::load(&a.scene, &a.set)?;
    let file = a.scene.display().to_string();
    if params.dimension != 3 {
        bail!(
            "{file}: grid.box: dlm foam-case needs a 3D scene, got {}D",
            params.dimension
        );
    }
    // Length and density factors to SI; products rounded to 12 significant digits so the case
    // reads 0.00635, not 0.006350000000000001.
    let (l, rho) = match a.units {
        Units::Cgs => (0.01, 1000.0),
        Units::Si => (1.0, 1.0),
    };
    // The particles exactly as a run starts them (validated by the scene pass, the bed file
    // resolved against the scene's folder).
    let pp = params.particles.as_ref().with_context(|| {
        format!("{file}: no [particles] table: the DPMFoam twin needs the bed")
    })?;
    let r0 = pp.particles[0].radius;
    let rho_p = pp.particles[0].density;
    if let Some(id) = pp
        .particles
        .iter()
        .position(|p| (p.radius - r0).abs() > 1e-9 * r0 || (p.density - rho_p).abs() > 1e-9 * rho_p)
    {
        bail!(
            "{file}: particles: DPMFoam's manualInjection here takes one size and density; {} differs from particle 0 (radius {r0}, density {rho_p})",
            pp.keys[id]
        );
    }
    // Faces: each pair of sides walls (no-slip) or periodic (cyclic); the bottom an inflow
    // along +z (or a wall: no inflow); the top is DPMFoam's outlet whatever the scene prescribes
    // there.
    let names = [["x-lo", "x-hi"], ["y-lo", "y-hi"], ["z-lo", "z-hi"]];
    let mut periodic = [false; 2];
    for (ax, pair) in names.iter().enumerate().take(2) {
        periodic[ax] = matches!(params.boundaries.faces[ax][0], FaceBc::Periodic);
        for (s, n) in pair.iter().enumerate() {
            let f = &params.boundaries.faces[ax][s];
            if !(matches!(f, FaceBc::Wall { .. }) || periodic[ax] && matches!(f, FaceBc::Periodic)) {
                bail!(
                    "{file}: boundaries.{n}: the DPMFoam twin's sides are no-slip walls or periodic pairs (cyclic); expected a wall{}, got {f:?}",
                    if periodic[ax] { " or periodic" } else { "" }
                );
            }
        }
    }
    let inflow = match &params.boundaries.faces[2][0] {
        FaceBc::Wall { .. } => 0.0,
        FaceBc::Inflow { velocity, .. }
            if velocity[0] == 0.0 && velocity[1] == 0.0 && velocity[2] >= 0.0 =>
        {
            velocity[2]
        }
        other => bail!(
            "{file}: boundaries.z-lo: expected a wall or a uniform upward inflow (0, 0, U ≥ 0), got {other:?}"
        ),
    };
    if matches!(params.boundaries.faces[2][1], FaceBc::Periodic) {
        bail!(
            "{file}: boundaries.z-hi: expected a wall, inflow or outflow (DPMFoam's outlet), got periodic"
        );
    }
    let g = params.gravity;
    if g[0] != 0.0 || g[1] != 0.0 || g[2] >= 0.0 {
        bail!(
            "{file}: fluid.gravity: expected gravity along −z, got {:?}",
            g
        );
    }
    let hi: Vec<f64> = (0..3)
        .map(|ax| params.origin[ax] + params.cells[ax] as f64 * params.h)
        .collect();
    let sig = |x: f64| -> f64 { format!("{x:.11e}").parse().unwrap_or(x) };
    let d = sig(2.0 * r0 * l);
    let cells = match &a.cells {
        Some(c) if c.len() == 3 => [c[0], c[1], c[2]],
        Some(c) => bail!("--cells: expected NX,NY,NZ (three numbers), got {} number(s)", c.len()),
        None => [0, 1, 2]
            .map(|ax| (((hi[ax] - params.origin[ax]) * l / (3.0 * d)).floor() as usize).max(1)),
    };
    let until = a.until.or(match params.length {
        scene::RunLength::Until(t) => Some(t),
        scene::RunLength::Steps(_) => None,
    });
    let Some(end_time) = until else {
        bail!(
            "{file}: time: the scene runs a number of steps; give the DPMFoam end time with --until"
        );
    };
    if a.dt > end_time {
        bail!(
            "--dt {} s: longer than the run (end time {end_time} s{}); expected a step of at most the end time",
            a.dt,
            if a.until.is_some() { ", --until" } else { ", the scene's time.until" }
        );
    }
    let fluid = DpmFluid::from_density(
        params.fluid.density * rho,
        sig(params.fluid.viscosity * l * l),
        match a.ddt {
            Ddt::Auto => None,
            Ddt::Euler => Some(false),
            Ddt::Steady => Some(true),
        },
    );
    let liquid = fluid.liquid;
    let case = DpmCase {
        box_lo: params.origin.map(|x| sig(x * l)),
        box_hi: [sig(hi[0] * l), sig(hi[1] * l), sig(hi[2] * l)],
        cells,
        fluid,
        particles: DpmParticles::new(
            pp.particles.iter().map(|p| [0, 1, 2].map(|a| sig(p.position[a] * l))).collect(),
            d,
            sig(rho_p * rho),
            TESTED_MATERIAL,
        ),
        inflow_velocity: sig(inflow * l),
        periodic,
        drag: a.drag.into(),
        gravity: g.map(|x| sig(x * l)),
        dt: a.dt,
        end_time,
        write_interval: a.write_interval,
    };
    write_dpm_case(&a.dir, &case)
        .with_context(|| format!("{file}: cannot write the DPMFoam case {}", a.dir.display()))?;
    // Say where the case came from.
    let readme = a.dir.join("README");
    let mut text = std::fs::read_to_string(&readme)
        .with_context(|| format!("cannot read {}", readme.display()))?;
    let ramp = match &params.boundaries.faces[2][0] {
        FaceBc::Inflow { ramp: Some(t), .. } if inflow > 0.0 => format!(
            "The scene ramps the inflow as 1 - exp(-t/{t}); DPMFoam's interstitialInletVelocity takes a fixed value, so the\ncase starts at the full velocity (the ramp is {:.1} % of the run).\n",
            100.0 * t / end_time
        ),
        _ => String::new(),
    };
    text = format!(
        "Written by `dlm foam-case {} {}` from the scene's own particles ({} units converted to SI).\n{ramp}\n{text}",
        a.scene.display(),
        a.dir.display(),
        match a.units {
            Units::Cgs => "cgs",
            Units::Si => "SI",
        }
    );
    dlm_core::io::write_atomic(&readme, text.as_bytes())
        .with_context(|| format!("cannot write {}", readme.display()))?;
    eprintln!(
        "{} particles, {}x{}x{} cells, inflow {} m/s, {} set-up ({}, {}{}), end time {end_time} s; wrote {}",
        case.particles.positions.len(),
        cells[0],
        cells[1],
        cells[2],
        case.inflow_velocity,
        if liquid { "liquid" } else { "gas" },
        if case.fluid.steady_alpha_ddt {
            "ddt(alpha) steadyState"
        } else {
            "Euler ddt"
        },
        case.drag.foam_name(),
        match periodic {
            [true, true] => ", cyclic sides",
            [true, false] => ", cyclic x sides",
            [false, true] => ", cyclic y sides",
            [false, false] => "",
        },
        a.dir.display()
    );
    Ok(())
}
