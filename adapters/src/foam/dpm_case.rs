//! A DPMFoam (unresolved CFD-DEM) case for a bed in a box: the twin of a resolved run.
//!
//! The set-up is docs/peers.md's tested one. For a liquid (`DpmFluid::liquid`) it is the
//! "recommended liquid–solid set-up" of the Addendum: `ddt(alpha.<phase>) steadyState` (drops
//! `fvc::ddt(alpha_c)` from DPMFoam's pressure equation — without it, particle-centroid
//! void-fraction jumps at face crossings drive metre-per-second jets and the bed blows up; with
//! it continuity is ∇·(α_c u) = 0, exact for a statistically steady bed, approximate in
//! transients), ErgunWenYuDrag + gravity (which includes buoyancy) + pressureGradient +
//! virtualMass (Cvm 0.5), `cell` interpolation including `DUcDt`, `U semiImplicit 1`. For a
//! gas it is the §1.6 set-up (Euler ddt, ErgunWenYuDrag + gravity). Both use `cell`
//! interpolation (`cellPoint` under-predicts drag next to no-slip walls, gotcha 5), pair and
//! wall spring–slider–dashpot collisions with 12 resolution steps, and `manualInjection` of
//! `constant/kinematicCloudPositions` (with its FoamFile header, gotcha 8) at t = 0.
//!
//! Patches: `bottom` (z = lo: `interstitialInletVelocity` with the **superficial** inflow
//! velocity, `fixedFluxPressure`), `top` (z = hi: `pressureInletOutletVelocity`, p = 0),
//! `walls` (the sides: `noSlip`). Sides marked periodic ([`DpmCase::periodic`]) are instead
//! `cyclic` pairs (`xlo`/`xhi`, `ylo`/`yhi`): the mesh, the fields and the particles' tracking
//! wrap there (checked with the real DPMFoam in `adapters/tests/dpm_peer.rs`). p is kinematic,
//! as DPMFoam wants. The drag law is one of v1912's particle forces ([`DpmDrag`]).
//! DPMFoam needs cells several particle diameters wide (gotcha 6): cells narrower than 3 d
//! along an axis with more than one cell are refused.

use super::header::{foam_header, num};
use crate::atomic::create_dir;
use crate::{AdapterError, ParticleFrame, atomic_write};
use std::path::Path;

/// Density (kg/m³) from which a continuous phase counts as a liquid and gets the liquid–solid
/// set-up of the module doc. Gases at the pressures a bed sees are below 10 kg/m³ and liquids
/// above 500 kg/m³ (water 1000, oils 800–950); 100 lies between both with an order of
/// magnitude's margin. The choice matters because the gas set-up (Euler `ddt(alpha)`) blows a
/// liquid bed up.
pub const LIQUID_MIN_DENSITY: f64 = 100.0;

/// The contact material of docs/peers.md's tested DPMFoam cases: the values of DPMFoam's Goldschmidt
/// tutorial (Young's modulus 1e8 Pa, Poisson's ratio 0.35, restitution 0.97, friction 0.09).
/// The twin of a resolved run takes them because the resolved run's contact laws (e.g. the
/// short-range repulsion) have no DPMFoam analogue; the tutorial's are the ones the set-up was
/// tested with.
pub const TESTED_MATERIAL: DpmMaterial = DpmMaterial { youngs_modulus: 1e8, poisson_ratio: 0.35, restitution: 0.97, friction: 0.09 };

/// The drag laws of DPMFoam v1912 (`particleForces`; the library offers these four for spheres).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum DpmDrag {
    /// `ErgunWenYuDrag`: Ergun below α_c = 0.8, Wen & Yu above (docs/peers.md's tested set-up).
    ErgunWenYu,
    /// `WenYuDrag`: Wen & Yu at every voidage.
    WenYu,
    /// `PlessisMasliyahDrag`: du Plessis & Masliyah's packed-bed law.
    PlessisMasliyah,
    /// `sphereDrag`: a single sphere's drag (Putnam's C_d), no voidage function.
    Sphere,
}

impl DpmDrag {
    /// The `particleForces` entry for continuous phase `ph` (the voidage laws read the fluid
    /// fraction `alpha.<ph>`; `sphereDrag` takes no coefficients).
    fn entry(self, ph: &str) -> String {
        match self {
            DpmDrag::Sphere => format!("{};", self.foam_name()),
            _ => format!("{:<16} {{ alphac alpha.{ph}; }}", self.foam_name()),
        }
    }

    /// The v1912 name of the particle force.
    pub fn foam_name(self) -> &'static str {
        match self {
            DpmDrag::ErgunWenYu => "ErgunWenYuDrag",
            DpmDrag::WenYu => "WenYuDrag",
            DpmDrag::PlessisMasliyah => "PlessisMasliyahDrag",
            DpmDrag::Sphere => "sphereDrag",
        }
    }
}

/// A contact material of the DPMFoam spring–slider–dashpot model.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct DpmMaterial {
    /// Young's modulus (Pa).
    pub youngs_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Restitution.
    pub restitution: f64,
    /// Friction coefficient.
    pub friction: f64,
}

impl DpmFluid {
    /// The phase of `density` (kg/m³) and kinematic viscosity (m²/s): `water` (a liquid, with
    /// the liquid–solid set-up) from [`LIQUID_MIN_DENSITY`] up, else `air`. `steady_alpha_ddt`
    /// overrides the set-up's continuity form (`None`: steady for a liquid, Euler for a gas).
    pub fn from_density(density: f64, kinematic_viscosity: f64, steady_alpha_ddt: Option<bool>) -> Self {
        let liquid = density >= LIQUID_MIN_DENSITY;
        Self {
            name: if liquid { "water".into() } else { "air".into() },
            density,
            kinematic_viscosity,
            liquid,
            steady_alpha_ddt: steady_alpha_ddt.unwrap_or(liquid),
        }
    }
}

/// The continuous phase.
#[derive(Clone, Debug, PartialEq)]
pub struct DpmFluid {
    /// Phase name used in every file (`U.<name>`, `alpha.<name>`, …), e.g. `water` or `air`.
    pub name: String,
    /// Density (kg/m³).
    pub density: f64,
    /// Kinematic viscosity (m²/s).
    pub kinematic_viscosity: f64,
    /// True for a liquid: use the liquid–solid set-up (see the module doc).
    pub liquid: bool,
    /// `ddt(alpha.<name>) steadyState` (the liquid fix, see the module doc). Normally equal to
    /// `liquid`; `false` with a liquid writes the v1912 default (Euler) to show the blow-up.
    pub steady_alpha_ddt: bool,
}

/// The spheres (one size: `manualInjection` with a `fixedValue` size distribution).
#[derive(Clone, Debug, PartialEq)]
pub struct DpmParticles {
    /// Centres (m).
    pub positions: Vec<[f64; 3]>,
    /// Diameter (m).
    pub diameter: f64,
    /// Density (kg/m³).
    pub density: f64,
    /// Young's modulus used by the wall model (Pa).
    pub youngs_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Restitution of particle–wall rebounds.
    pub restitution: f64,
    /// Friction coefficient of pair and wall contacts.
    pub friction: f64,
}

impl DpmParticles {
    /// Spheres at `positions` (m) of one `diameter` (m) and `density` (kg/m³), of `material`.
    pub fn new(positions: Vec<[f64; 3]>, diameter: f64, density: f64, material: DpmMaterial) -> Self {
        let DpmMaterial { youngs_modulus, poisson_ratio, restitution, friction } = material;
        Self { positions, diameter, density, youngs_modulus, poisson_ratio, restitution, friction }
    }

    /// The spheres of `frame` (e.g. a LIGGGHTS bed via `Packing::to_frame`) with the given
    /// material. All radii must agree to 1e-9 relative (manualInjection here injects one
    /// size); the error names the first particle that differs.
    pub fn from_frame(
        frame: &ParticleFrame,
        density: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
        restitution: f64,
        friction: f64,
    ) -> Result<Self, AdapterError> {
        frame.check()?;
        let r0 = *frame
            .radius
            .first()
            .ok_or_else(|| AdapterError::input("frame", "at least one particle"))?;
        if let Some(i) = frame
            .radius
            .iter()
            .position(|&r| (r - r0).abs() > 1e-9 * r0)
        {
            return Err(AdapterError::input(
                format!("particle {}", frame.id[i]),
                format!(
                    "the radius of the other particles ({r0:e} m) for a one-size DPMFoam injection, got {:e} m",
                    frame.radius[i]
                ),
            ));
        }
        Ok(Self {
            positions: frame.position.clone(),
            diameter: 2.0 * r0,
            density,
            youngs_modulus,
            poisson_ratio,
            restitution,
            friction,
        })
    }
}

/// A DPMFoam case: box, mesh, fluid, particles, inflow and run control.
#[derive(Clone, Debug, PartialEq)]
pub struct DpmCase {
    /// Lower box corner (m).
    pub box_lo: [f64; 3],
    /// Upper box corner (m).
    pub box_hi: [f64; 3],
    /// Cells per axis (cells may be non-cubic).
    pub cells: [usize; 3],
    /// The fluid.
    pub fluid: DpmFluid,
    /// The spheres.
    pub particles: DpmParticles,
    /// Superficial inflow velocity through the bottom face, along +z (m/s).
    pub inflow_velocity: f64,
    /// Per side axis (x, y): true for a `cyclic` pair of patches, false for no-slip walls.
    pub periodic: [bool; 2],
    /// The drag law.
    pub drag: DpmDrag,
    /// Gravity (m/s²).
    pub gravity: [f64; 3],
    /// Time step (s).
    pub dt: f64,
    /// End time (s).
    pub end_time: f64,
    /// Interval between written time folders (s).
    pub write_interval: f64,
}

impl DpmCase {
    /// Check the case; the error names the field and what was expected.
    pub fn check(&self) -> Result<(), AdapterError> {
        let bad = |w: &str, m: String| Err(AdapterError::input(format!("DpmCase.{w}"), m));
        let p = &self.particles;
        for a in 0..3 {
            if !(self.box_lo[a] < self.box_hi[a]) || self.cells[a] == 0 {
                return bad(
                    "box_hi",
                    format!(
                        "box_hi > box_lo and ≥ 1 cell on every axis, got {:?} {:?} {:?}",
                        self.box_lo, self.box_hi, self.cells
                    ),
                );
            }
            let w = (self.box_hi[a] - self.box_lo[a]) / self.cells[a] as f64;
            if self.cells[a] > 1 && w < 3.0 * p.diameter {
                return bad(
                    "cells",
                    format!(
                        "cells at least 3 particle diameters wide on axis {a} (DPMFoam's particle-centroid void fraction, docs/peers.md gotcha 6): {w:e} m < 3 × {:e} m",
                        p.diameter
                    ),
                );
            }
        }
        let pos = |x: f64| x.is_finite() && x > 0.0;
        for (w, v) in [
            ("particles.diameter", p.diameter),
            ("particles.density", p.density),
            ("particles.youngs_modulus", p.youngs_modulus),
            ("fluid.density", self.fluid.density),
            ("fluid.kinematic_viscosity", self.fluid.kinematic_viscosity),
            ("dt", self.dt),
            ("end_time", self.end_time),
            ("write_interval", self.write_interval),
        ] {
            if !pos(v) {
                return bad(w, format!("a finite positive value, got {v}"));
            }
        }
        if self.fluid.name.is_empty() || !self.fluid.name.chars().all(|c| c.is_ascii_alphanumeric())
        {
            return bad(
                "fluid.name",
                format!(
                    "a phase name of ASCII letters and digits, got {:?}",
                    self.fluid.name
                ),
            );
        }
        if p.positions.is_empty() {
            return bad("particles.positions", "at least one particle".into());
        }
        for (i, x) in p.positions.iter().enumerate() {
            for a in 0..3 {
                if !(x[a] > self.box_lo[a] && x[a] < self.box_hi[a]) {
                    return bad(
                        "particles.positions",
                        format!("particle {i} at {x:?} is not strictly inside the box"),
                    );
                }
            }
        }
        if !self.inflow_velocity.is_finite() || self.inflow_velocity < 0.0 {
            return bad(
                "inflow_velocity",
                format!(
                    "≥ 0 (upward superficial velocity), got {}",
                    self.inflow_velocity
                ),
            );
        }
        Ok(())
    }
}

/// Write `case` into `dir` (mesh by blockMesh, `0/`, `constant/`, `system/`, an `Allrun`
/// script running `blockMesh` then `DPMFoam`, and a README saying what the set-up assumes).
pub fn write_dpm_case(dir: &Path, case: &DpmCase) -> Result<(), AdapterError> {
    case.check()?;
    for s in ["0", "constant", "system"] {
        create_dir(&dir.join(s))?;
    }
    let ph = &case.fluid.name;
    let p = &case.particles;
    let (lo, hi, n) = (case.box_lo, case.box_hi, case.cells);
    let w = |rel: &str, class: &str, body: String| -> Result<(), AdapterError> {
        let (loc, obj) = rel.rsplit_once('/').unwrap_or(("", rel));
        let s = foam_header(class, Some(loc), obj, None) + &body;
        atomic_write(&dir.join(rel), s.as_bytes())
    };
    let v = |x: [f64; 3]| format!("({} {} {})", num(x[0]), num(x[1]), num(x[2]));
    let corner =
        |i: usize, j: usize, k: usize| v([[lo[0], hi[0]][i], [lo[1], hi[1]][j], [lo[2], hi[2]][k]]);
    // The four sides (faces of the block's vertices 0–7), walls or cyclic pairs.
    let side_faces = [["(3 0 4 7)", "(1 2 6 5)"], ["(0 1 5 4)", "(2 3 7 6)"]];
    let mut walls = Vec::new();
    let mut sides = String::new();
    let mut cyclic = Vec::new();
    for (ax, name) in ["x", "y"].into_iter().enumerate() {
        if case.periodic[ax] {
            for (s, (me, other)) in [("lo", "hi"), ("hi", "lo")].into_iter().enumerate() {
                sides += &format!("    {name}{me} {{ type cyclic; neighbourPatch {name}{other}; faces ({}); }}\n", side_faces[ax][s]);
                cyclic.push(format!("{name}{me}"));
            }
        } else {
            walls.extend(side_faces[ax]);
        }
    }
    if !walls.is_empty() {
        sides += &format!("    walls  {{ type wall; faces ({}); }}\n", walls.join(" "));
    }
    // The side entries of a field's boundaryField: no-slip (`wall`) or cyclic.
    let side_bc = |wall: &str| -> String {
        let mut t = String::new();
        if !walls.is_empty() {
            t += &format!("    walls  {{ {wall} }}\n");
        }
        if !cyclic.is_empty() {
            t += &format!("    \"({})\" {{ type cyclic; }}\n", cyclic.join("|"));
        }
        t
    };
    w(
        "system/blockMeshDict",
        "dictionary",
        format!(
            "scale 1;\nvertices\n(\n    {} {} {} {}\n    {} {} {} {}\n);\nblocks ( hex (0 1 2 3 4 5 6 7) ({} {} {}) simpleGrading (1 1 1) );\nedges ();\nboundary\n(\n    bottom {{ type wall; faces ((0 3 2 1)); }}\n    top    {{ type wall; faces ((4 5 6 7)); }}\n{sides});\n",
            corner(0, 0, 0),
            corner(1, 0, 0),
            corner(1, 1, 0),
            corner(0, 1, 0),
            corner(0, 0, 1),
            corner(1, 0, 1),
            corner(1, 1, 1),
            corner(0, 1, 1),
            n[0],
            n[1],
            n[2],
            sides = sides,
        ),
    )?;
    w(
        "system/controlDict",
        "dictionary",
        format!(
            "application DPMFoam;\nstartFrom latestTime;\nstartTime 0;\nstopAt endTime;\nendTime {};\ndeltaT {};\nwriteControl runTime;\nwriteInterval {};\npurgeWrite 0;\nwriteFormat ascii;\nwritePrecision 10;\nwriteCompression off;\ntimeFormat general;\ntimePrecision 8;\nrunTimeModifiable no;\nadjustTimeStep no;\n",
            num(case.end_time),
            num(case.dt),
            num(case.write_interval)
        ),
    )?;
    let ddt = if case.fluid.steady_alpha_ddt {
        format!(
            "ddtSchemes\n{{\n    default Euler;\n    ddt(alpha.{ph}) steadyState;   // liquid-solid fix, docs/peers.md Addendum sec. 2\n}}\n"
        )
    } else {
        "ddtSchemes { default Euler; }\n".to_string()
    };
    w(
        "system/fvSchemes",
        "dictionary",
        format!(
            "{ddt}gradSchemes {{ default Gauss linear; }}\ndivSchemes\n{{\n    default none;\n    div(alphaPhi.{ph},U.{ph}) Gauss linearUpwindV unlimited;\n    div(((alpha.{ph}*nuEff.{ph})*dev2(T(grad(U.{ph}))))) Gauss linear;\n}}\nlaplacianSchemes {{ default Gauss linear corrected; }}\ninterpolationSchemes {{ default linear; }}\nsnGradSchemes {{ default corrected; }}\n"
        ),
    )?;
    w(
        "system/fvSolution",
        "dictionary",
        format!(
            "solvers\n{{\n    \"(p|kinematicCloud:theta)\" {{ solver GAMG; tolerance 1e-06; relTol 0.01; smoother GaussSeidel; }}\n    \"(p|kinematicCloud:theta)Final\" {{ solver GAMG; tolerance 1e-06; relTol 0; smoother GaussSeidel; }}\n    \"(U.{ph}|k|omega)\" {{ solver smoothSolver; smoother symGaussSeidel; tolerance 1e-05; relTol 0.1; }}\n    \"(U.{ph}|k|omega)Final\" {{ solver smoothSolver; smoother symGaussSeidel; tolerance 1e-05; relTol 0; }}\n}}\nPIMPLE {{ nOuterCorrectors 1; nCorrectors 2; momentumPredictor yes; nNonOrthogonalCorrectors 0; pRefCell 0; pRefValue 0; }}\nrelaxationFactors {{}}\n"
        ),
    )?;
    w(
        "constant/g",
        "uniformDimensionedVectorField",
        format!("dimensions [0 1 -2 0 0 0 0];\nvalue {};\n", v(case.gravity)),
    )?;
    w(
        "constant/transportProperties",
        "dictionary",
        format!(
            "continuousPhase {ph};\nrho.{ph} {};\ntransportModel Newtonian;\nnu {};\n",
            num(case.fluid.density),
            num(case.fluid.kinematic_viscosity)
        ),
    )?;
    w(
        &format!("constant/turbulenceProperties.{ph}"),
        "dictionary",
        "simulationType laminar;\n".into(),
    )?;
    let (interp, forces) = if case.fluid.liquid {
        (
            format!("rho.{ph} cell; U.{ph} cell; mu.{ph} cell; DUcDt cell;"),
            format!(
                "        {drag}\n        gravity;                                 // m g (1 - rho_c/rho_p): includes buoyancy\n        pressureGradient {{ U U.{ph}; }}           // m (rho_c/rho_p) DUc/Dt: no hydrostatic part\n        virtualMass      {{ U U.{ph}; Cvm 0.5; }}\n",
                drag = case.drag.entry(ph)
            ),
        )
    } else {
        (
            format!("rho.{ph} cell; U.{ph} cell; mu.{ph} cell;"),
            format!("        {}\n        gravity;\n", case.drag.entry(ph)),
        )
    };
    let d = num(p.diameter);
    w(
        "constant/kinematicCloudProperties",
        "dictionary",
        format!(
            "solution\n{{\n    active true;  coupled true;  transient yes;  cellValueSourceCorrection off;\n    interpolationSchemes {{ {interp} }}   // cell, not cellPoint (docs/peers.md gotcha 5)\n    integrationSchemes   {{ U Euler; }}\n    sourceTerms          {{ schemes {{ U semiImplicit 1; }} }}\n}}\nconstantProperties\n{{\n    parcelTypeId 1;  rhoMin 1e-15;  minParcelMass 1e-15;\n    rho0 {};  youngsModulus {};  poissonsRatio {};  constantVolume false;\n    alphaMax 0.99;\n}}\nsubModels\n{{\n    particleForces\n    {{\n{forces}    }}\n    injectionModels\n    {{\n        model1\n        {{\n            type manualInjection;  massTotal 0;  parcelBasisType fixed;  nParticle 1;  SOI 0;\n            positionsFile \"kinematicCloudPositions\";\n            U0 (0 0 0);\n            sizeDistribution {{ type fixedValue; fixedValueDistribution {{ value {d}; }} }}\n        }}\n    }}\n    dispersionModel none;\n    patchInteractionModel standardWallInteraction;\n    standardWallInteractionCoeffs {{ type rebound; e {}; mu {}; }}\n    heatTransferModel none;  surfaceFilmModel none;  stochasticCollisionModel none;  radiation off;\n    collisionModel pairCollision;\n    pairCollisionCoeffs\n    {{\n        maxInteractionDistance {d};\n        writeReferredParticleCloud no;\n        pairModel pairSpringSliderDashpot;\n        pairSpringSliderDashpotCoeffs\n        {{ useEquivalentSize no; alpha 0.02; b 1.5; mu {}; cohesionEnergyDensity 0; collisionResolutionSteps 12; }};\n        wallModel wallSpringSliderDashpot;\n        wallSpringSliderDashpotCoeffs\n        {{ useEquivalentSize no; collisionResolutionSteps 12; youngsModulus {}; poissonsRatio {};\n          alpha 0.01; b 1.5; mu {}; cohesionEnergyDensity 0; }};\n        U U.{ph};\n    }}\n}}\ncloudFunctions {{}}\n",
            num(p.density),
            num(p.youngs_modulus),
            num(p.poisson_ratio),
            num(p.restitution),
            num(p.friction),
            num(p.friction),
            num(p.youngs_modulus),
            num(p.poisson_ratio),
            num(p.friction)
        ),
    )?;
    let mut pos = format!("{}\n(\n", p.positions.len());
    for x in &p.positions {
        pos += &v(*x);
        pos += "\n";
    }
    pos += ")\n";
    w("constant/kinematicCloudPositions", "vectorField", pos)?;
    let uin = num(case.inflow_velocity);
    w(
        &format!("0/U.{ph}"),
        "volVectorField",
        format!(
            "dimensions [0 1 -1 0 0 0 0];\ninternalField uniform (0 0 0);\nboundaryField\n{{\n{sides}    top    {{ type pressureInletOutletVelocity; phi phi.{ph}; inletValue uniform (0 0 0); value uniform (0 0 0); }}\n    bottom {{ type interstitialInletVelocity; inletVelocity uniform (0 0 {uin}); value uniform (0 0 {uin}); phi phi.{ph}; alpha alpha.{ph}; }}   // superficial velocity\n}}\n",
            sides = side_bc("type noSlip;")
        ),
    )?;
    w(
        "0/p",
        "volScalarField",
        format!(
            "dimensions [0 2 -2 0 0 0 0];\ninternalField uniform 0;\nboundaryField\n{{\n{}    bottom {{ type fixedFluxPressure; value $internalField; }}\n    top    {{ type fixedValue; value $internalField; }}\n}}\n",
            side_bc("type fixedFluxPressure; value $internalField;")
        ),
    )?;
    let allrun = "#!/bin/sh\n# Mesh and run this DPMFoam case (written by dlm adapters::foam::write_dpm_case).\ncd \"${0%/*}\" || exit 1\nexport WM_PROJECT_DIR=${WM_PROJECT_DIR:-/usr/share/openfoam}\nblockMesh > log.blockMesh 2>&1 || exit 1\nDPMFoam   > log.DPMFoam   2>&1 || exit 1\n";
    atomic_write(&dir.join("Allrun"), allrun.as_bytes())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let path = dir.join("Allrun");
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))
            .map_err(|e| AdapterError::io(&path, e))?;
    }
    let readme = format!(
        "DPMFoam twin written by dlm adapters::foam::write_dpm_case.\n\n{} spheres, d = {d} m, rho_p = {} kg/m3, in {} (rho = {} kg/m3, nu = {} m2/s),\nsuperficial inflow {uin} m/s through `bottom`, {}x{}x{} cells, dt = {} s, end time {} s.\nSides: x {}, y {}; drag law {}.\n\n{}\nRun: ./Allrun (OpenFOAM v1912, DPMFoam).\n",
        p.positions.len(),
        num(p.density),
        ph,
        num(case.fluid.density),
        num(case.fluid.kinematic_viscosity),
        n[0],
        n[1],
        n[2],
        num(case.dt),
        num(case.end_time),
        if case.periodic[0] { "cyclic" } else { "no-slip walls" },
        if case.periodic[1] { "cyclic" } else { "no-slip walls" },
        case.drag.foam_name(),
        if case.fluid.steady_alpha_ddt {
            format!(
                "Liquid set-up: `ddt(alpha.{ph}) steadyState` removes the time derivative of the fluid volume\nfraction from DPMFoam's continuity, so the fluid is not displaced by moving particles\n(continuity div(alpha_c u) = 0). This is a model change: exact for a statistically steady\nbed, approximate for transients; trust mean expansion and pressure drop, not expansion rates.\nWithout it a liquid bed blows up in DPMFoam v1912 (docs/peers.md Addendum).\n"
            )
        } else {
            format!(
                "{} set-up: Euler ddt for all fields (the void-fraction time derivative is kept).\n",
                if case.fluid.liquid {
                    "Liquid (without the fix)"
                } else {
                    "Gas"
                }
            )
        }
    );
    atomic_write(&dir.join("README"), readme.as_bytes())
}
