//! Rigid particles (disks in 2D, spheres in 3D) and the DLM/FD rigidity constraint.
//!
//! # What is solved
//! The seed paper's fictitious-domain formulation (eqs. 29–31): the fluid fills the whole box,
//! and a multiplier λ supported on each particle P enforces the rigid motion
//! `u = V + ω × (x − G)` on P (eq. 31), while each particle obeys the momentum balance of
//! eq. (30),
//!
//! ```text
//! (1 − ρf/ρs) M dV/dt          = (1 − ρf/ρs) M g + F_ext − ∫_P λ,
//! (1 − ρf/ρs) I dω/dt          =                   T_ext − ∫_P r × λ,     r = x − G,
//! ```
//!
//! (for a ball ω × Iω = 0). The fluid's own ρf g is absorbed into the reduced pressure (the
//! fluid stepper applies no gravity), which is why only the *excess* weight acts on P.
//!
//! # Time discretisation: the DLM step as a rigid projection
//! The simulation loop first advances the fluid over the whole box (advection, viscous step,
//! projection) to ũ, then runs the particle stages of `coupling`, whose DLM stage is
//! [`ParticleSystem::dlm_step`]. That step is the seed references'
//! DLM/FD fractional step (Glowinski, Pan, Hesla, Joseph & Périaux, J. Comput. Phys. 169
//! (2001), step "n+2/3 → n+1")
//!
//! ```text
//! ρf (u − ũ)/Δt = λ  on P,    (1 − ρf/ρs) M (V − Vⁿ)/Δt = (1 − ρf/ρs) M g + F_ext − ∫_P λ,
//! (1 − ρf/ρs) I (ω − ωⁿ)/Δt = T_ext − ∫_P r × λ,     u = V + ω × r on P,
//! ```
//!
//! with the L²(P) scalar product for ⟨λ, v⟩ (eq. 32 with δ = 0). With that choice the saddle
//! point problem the seed solves by Uzawa–CG decouples face by face and particle by particle
//! and is solved exactly by elimination (the rigid projection of Patankar 2001 and Sharma &
//! Patankar, J. Comput. Phys. 205 (2005)), so [`DlmInfo::iterations`] is 1. The H¹-type product
//! of eq. (32) with δ > 0 (which smooths λ but couples the faces) would need the Uzawa loop;
//! it is not implemented.
//!
//! **Surfaces.** How the constraint meets the grid is the scene key `particles.boundary`
//! ([`SurfaceTreatment`]). The default is the marker surface (`"markers"`, below); the volume
//! fraction (`"volume-fraction"`, described first, as the other two build on its step) and the
//! sharp interface (`"interpolated"`) are options.
//!
//! Discretely, with the volume fraction, face f of component a carries a solid fraction φ_f (see [`footprint`]) and the
//! rigid velocity `U_f = J_f q`, where q = (V, ω) and J_f is the row of the map
//! q ↦ (V + ω × r_f)·e_a. The constraint holds on the φ-weighted share of the face:
//! `u_f = (1 − φ_f) ũ_f + φ_f U_f`, i.e. `λ_f = ρf φ_f (U_f − ũ_f)/Δt`. Inserting this into the
//! particle balance with `A = Σ_f φ_f h^D J_fᵀ J_f` and `b = Σ_f φ_f h^D J_fᵀ ũ_f` (so that the
//! fluid gains exactly `ρf (A q − b)` of momentum) gives, for a free particle, a system in the
//! D + 1 (2D) or D + 3 (3D) unknowns q.
//!
//! **Mass treatment (deviation, documented):** eq. (30)'s excess inertia (1 − ρf/ρs)𝕄,
//! 𝕄 = diag(M, I), is taken as `𝕄 − ρf A` (the particle's inertia minus that of the *discrete*
//! fictitious fluid the footprint carries), while the excess weight stays analytic,
//! (ρs − ρf)|P| g. The system is then
//!
//! ```text
//! 𝕄 q = (𝕄 − ρf A) qⁿ + (ρs − ρf)|P| g̃ Δt + (Q_ext − Q_prev) Δt + ρf b,     g̃ = (g, 0),
//! ```
//!
//! whose matrix 𝕄 is SPD for every ρs > 0 (ρs = ρf and ρs < ρf included), which gives exactly
//! (1 − ρf/ρs) g Δt in quiescent fluid, and keeps a particle moving with a rigid fluid exactly
//! rigid. With A ≈ diag(|P|, I/ρs) it is the brief's
//! `V = [(ρs − ρf)|P|(Vⁿ + gΔt) + F_ext Δt + ρf ∫_P ũ]/(ρs|P|)`.
//!
//! **Incremental multiplier (deviation).** The plain projection imposes rigidity only after the
//! viscous and projection sub-steps, which treat the particle interior as fluid, so the steady
//! drag depends on Δt through a slip layer of thickness ~√(νΔt). As in incremental pressure
//! projection, the previous step's multiplier λⁿ is therefore handed to the *next* fluid step as
//! a face forcing ([`ParticleSystem::fluid_face_forcing`], `NavierStokes::face_forcing`), the
//! DLM step solves only for the increment, and the particle receives the known part as
//! `Q_prev = Σ_f h^D J_fᵀ λⁿ_f` (momentum stays exactly conserved). The multiplier kept for the
//! next step is `λⁿ⁺¹_f = λⁿ_f + ρf φ_f (U_f − ũ_f)/Δt` on the current footprint; the steady drag
//! is then independent of Δt. Two consequences: (i) at steady state every footprint face is
//! rigid, so the footprint is drawn on a ball retracted to R − 0.15 h (disks) or R − 0.175 h
//! (spheres) ([`default_retraction`], scene key `particles.retraction`; a calibration on the
//! drag of cylinder and sphere arrays averaged over sub-cell positions), and faces with
//! φ < [`DEFAULT_MIN_FRACTION`] are left out (their multiplier would converge like
//! (1 − φ)^steps); (ii) light free particles (ρs < ρf) keep the plain projection, because their
//! explicit share of λⁿ feeds back and diverges; they keep the Δt-dependent slip. A loop that
//! never hands the multiplier to the fluid gets the plain projection for every particle.
//!
//! **Limitation of the volume fraction: the steady footprint is a set of whole faces.** Because the multiplier
//! accumulates until ũ = U on *every* footprint face, φ sets how fast a face becomes rigid, not
//! how rigid it ends up: at steady state the effective body is the set of faces with
//! φ ≥ [`DEFAULT_MIN_FRACTION`] on the retracted ball. That set changes in steps as the body
//! moves by a fraction of h, so the drag of a fixed body depends on its position within the
//! cell (a spread of a few per cent of the drag at 16 cells per diameter, falling with
//! resolution), and a moving particle's speed jitters as faces enter and leave the footprint.
//! The retraction is calibrated on the mean over sub-cell positions, which is what a moving
//! particle sees; one value does not fit both dimensions, hence the two defaults. A moving
//! particle also settles faster the farther it moves per step, since faces entering the
//! footprint at its front become rigid only over several steps; the excess scales with U Δt/d.
//! `dlm run` reports the largest U Δt/h (summary.json `max_particle_courant`) and warns above
//! 0.05. Measured values: docs/accuracy.md.
//!
//! **Sharp-interface option (`particles.boundary = "interpolated"`,
//! [`SurfaceTreatment::Interpolated`]).** The same step with another footprint: faces whose
//! centre lies inside the ball are rigid (weight 1), and the first faces outside, those whose
//! inward neighbour along the grid axis nearest the normal lies inside, are constrained by a
//! quadratic interpolation along that grid line through the surface point (relative velocity 0)
//! and the next two faces outward (`footprint::interpolated_faces`; direct forcing after Fadlun
//! et al., J. Comput. Phys. 161 (2000), one order higher). The target of such a face is
//! `J'_f q + Σ c_k ũ_k` with `J'_f = J_f − Σ c_k J_k`, so the particle solve keeps its form with
//! `A = Σ h^D J_fᵀ J'_f` and `b = Σ h^D J_fᵀ (ũ_f − Σ c_k ũ_k)`, and the lagged multiplier converges
//! to the interpolation condition instead of to rigidity. No retraction and no calibration; the
//! steady state moves smoothly with the position and converges at second order for fixed
//! bodies. It is not recommended for free particles: at coarse resolution (≈ 6 cells per diameter) its error is
//! larger than the volume fraction's, sub-cell gaps between bodies close, and several free
//! particles can diverge. Validated for fixed and prescribed bodies; `dlm run` warns when it is
//! used with free ones.
//!
//! **Marker surface (the default, `particles.boundary = "markers"`, [`SurfaceTreatment::Markers`]).** The
//! constraint at points on the sphere R − (a + b h/R)·h (defaults [`DEFAULT_MARKER_RETRACTION`]
//! and [`DEFAULT_MARKER_CURVATURE`], a calibration; a scene's `retraction` replaces both by a
//! constant), carried to the faces by a regularised delta; the multiplier is kept on the markers
//! (it moves with the particle), and the particle's update takes the fluid's momentum inside the
//! ball from the grid. A steady state that moves smoothly with the position, stable for free and
//! light particles, converging at about order 1.5–2 in h. Method and measurements: [`markers`],
//! docs/surface-study.md.
//!
//! Fixed and prescribed particles take q from their motion and only the multiplier is
//! computed. Positions advance by the trapezoidal rule `Gⁿ⁺¹ = Gⁿ + Δt (Vⁿ + Vⁿ⁺¹)/2`,
//! orientations by the exponential map of the mean ω. The footprint is taken at Gⁿ.
//!
//! Deviation from the seed: the seed uses finite elements with λ on a particle-attached point set
//! and Uzawa–CG. The marker surface keeps λ on a particle-attached point set too, but on the
//! surface only, carried to the faces by a regularised delta, and takes one direct forcing pass
//! per step instead of iterating to convergence; the volume fraction and the sharp interface keep
//! λ on the MAC faces themselves (the L² product). No surface iterates.
//!
//! # What is reported
//! * [`Particle::force_lambda`] `= −∫_P λ = −Q_prev − (ρf/Δt)(A q − b)` (force rows), and the
//!   torque rows: the momentum the constraint moved into the particle this step, per unit time.
//! * [`Particle::force`] and [`Particle::torque`] `= −∫_P λ + ρf (|P|, I/ρs)(q − qⁿ)/Δt`, i.e.
//!   `−∫_P λ + ρf |P| dV/dt`: the hydrodynamic force (viscous and
//!   reduced-pressure stress on ∂P), the full fluid force minus the hydrostatic buoyancy
//!   −ρf|P|g. From eq. (30): M dV/dt = (M − ρf|P|)g + F_ext + F ⇒ F = F_λ + ρf|P| dV/dt. For a
//!   fixed particle F = F_λ (the drag; in a periodic box driven by a body force f acting on the
//!   whole box, F = ρf f L^D at steady state). Torque about G likewise.
//!
//! # Cost and determinism
//! Footprints and the per-particle solves run in parallel over particles (rayon `par_iter` →
//! `collect`, which keeps order); every sum over a footprint runs in a fixed order inside one
//! task, and the velocity update is applied sequentially in particle order, so results do not
//! depend on the thread count. Work is O(faces covered by particles); the only grid-sized object
//! is a scratch array of per-face fraction sums (allocated once, touched only inside footprints),
//! used to scale faces shared by touching particles so that Σ_p φ_p ≤ 1 (the particles whose
//! footprints can share faces are found with the contacts' cell list). The footprints that
//! [`ParticleSystem::impose_rigid_velocity`] draws after DEM sub-steps are kept and reused by the
//! next step when the particle has not moved (bitwise key), so they are drawn once per step.
//!
//! # Collisions
//! Not computed here. The stages of `coupling` hand the contact forces of dem-collisions in
//! through [`ParticleSystem::set_external_forces`] (they enter the next DLM step as F_ext, T_ext
//! and are then cleared), or re-integrate the particles by DEM sub-steps after the DLM step and
//! make the fluid follow ([`ParticleSystem::apply_actual_motion`]).
//!
//! The lubrication correction of the unresolved film ([`lubrication`], scene `[lubrication]`)
//! enters through [`ParticleSystem::set_resistances`] as a load `F = f − C V` taken implicitly:
//! the free particle's system above becomes `(𝕄 + C Δt) q = … + f Δt`.

mod checkpoint_state;
pub mod config;
pub mod footprint;
mod footprint_cache;
mod follow_motion;
mod initial_velocity;
pub mod lubrication;
pub mod markers;
mod multiplier;
mod output;
mod particle;
mod particle_system;
mod projection;
mod rigid;
mod step_context;

pub use checkpoint_state::StateError;
pub use config::{
    BYTES_PER_FOOTPRINT_FACE, BYTES_PER_PARTICLE, BedFileConfig, KindConfig, LatticeConfig, MotionConfig, ParticleConfig, ParticleConfigError,
    ParticleSpec, ParticlesConfig, ParticlesContext, ParticlesParams, particle_memory, resolve_bed_path,
};
pub use footprint::{DEFAULT_SAMPLES, FaceWeight, Interp, ball_footprint, interpolated_faces};
pub use lubrication::{Lubrication, LubricationConfig, Resistance};
pub use output::{ParticleDiagnostics, ParticleState};
pub use particle::{Motion, Particle, PrescribedMotion};
pub use particle_system::{default_marker_curvature_for, default_retraction, default_retraction_for, DEFAULT_MARKER_CURVATURE, DEFAULT_MARKER_RETRACTION, DEFAULT_MIN_FRACTION, DEFAULT_RETRACTION_2D, DEFAULT_RETRACTION_3D, DlmInfo, ParticleError, ParticleSystem, SurfaceTreatment};
pub use step_context::StepContext;
