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
//! # Time discretisation: the DLM step
//! The simulation loop first advances the fluid over the whole box (advection, viscous step,
//! projection) to ũ, then runs the particle stages of `coupling`, whose DLM stage is
//! [`ParticleSystem::dlm_step`]: the seed references' DLM/FD fractional step (Glowinski, Pan,
//! Hesla, Joseph & Périaux, J. Comput. Phys. 169 (2001), step "n+2/3 → n+1")
//!
//! ```text
//! ρf (u − ũ)/Δt = λ  on P,    (1 − ρf/ρs) M (V − Vⁿ)/Δt = (1 − ρf/ρs) M g + F_ext − ∫_P λ,
//! (1 − ρf/ρs) I (ω − ωⁿ)/Δt = T_ext − ∫_P r × λ,     u = V + ω × r on P.
//! ```
//!
//! The seed solves this saddle-point problem by Uzawa–CG. Here λ is eliminated directly: the
//! change of the fluid is linear in q = (V, ω), so each particle's update is a (D + 1)- or
//! (D + 3)-unknown linear solve and [`DlmInfo::iterations`] is 1 (the rigid projection of Patankar
//! 2001 and Sharma & Patankar, J. Comput. Phys. 205 (2005)). How the constraint meets the grid is
//! the scene key `particles.boundary` ([`SurfaceTreatment`]).
//!
//! # The marker surface (the default, `"markers"`)
//! Method in [`markers`]; what follows is the step and where it departs from the seed.
//! - **Where the constraint holds.** At markers on the sphere of radius R − (a + b h/R)·h
//!   ([`DEFAULT_MARKER_RETRACTION`], [`DEFAULT_MARKER_CURVATURE`]), about h apart, attached to the
//!   centre. The velocity there is interpolated from the faces by the three-point kernel of Roma,
//!   Peskin & Berger (1999), and the same weights spread the marker force back. The interior of P
//!   is not forced.
//! - **One forcing pass.** The face change `d_f = Σ_l c_lf (R_l q − I_l ũ)` (R q the rigid
//!   velocity at the markers, I the interpolation) is linear in q. The particle's momentum balance
//!   takes the fluid's momentum inside P from the grid (Kempe & Fröhlich, J. Comput. Phys. 231
//!   (2012); Breugem, J. Comput. Phys. 231 (2012)), implicit in q:
//!
//!   ```text
//!   ρs |P| (q − qⁿ) = (ρs − ρf)|P| g̃ Δt + (Q_ext − Q_prev) Δt − ρf (A q − b) + ρf (I_P(uⁿ⁺¹) − I_P(uⁿ)),
//!   ```
//!
//!   with `ρf (A q − b)` the momentum the pass gives the fluid, `I_P(u)` the rigid-body moments of
//!   the fluid in the ball P, g̃ = (g, 0), and the inertia matrix written per unit ρs.
//!   `projection.rs` has the details.
//! - **The multiplier is kept on the markers**, `λ_l ← λ_l + ρf μ_l/Δt` with μ_l the marker's
//!   velocity defect. It is spread at the particle's new position as the next fluid step's face
//!   forcing ([`ParticleSystem::fluid_face_forcing`]), so it moves with the particle; the particle
//!   receives the part the fluid already got as `Q_prev`, and momentum is conserved exactly. As in
//!   incremental pressure projection, the DLM step then solves only for the increment. At steady
//!   state the markers move rigidly whatever Δt is, and the steady state is a smooth function of
//!   the particle's position in its cell.
//! - **Deviations from the seed, and why.** The seed fills P with collocation points and iterates
//!   Uzawa–CG to convergence. Here only the surface carries points (markers inside too make the body
//!   act about a cell larger), and there is one pass per step (two passes made a prescribed disk's
//!   drag depend more on the step, not less). The retraction a + b h/R is a calibration: fitted on
//!   the drag of fixed periodic arrays (square cylinder arrays φ = 0.1 and 0.3, the simple cubic
//!   sphere array φ = 0.064), validated on other arrays, Schäfer & Turek's channel and ten Cate's
//!   settling spheres. A scene's `particles.retraction` replaces it by a constant.
//! - **Limits** (measured in docs/accuracy.md): the effective radius for rotation is slightly
//!   smaller than for translation, so a rotating sphere's torque is a few per cent low, while a
//!   free sphere in shear spins at the right rate; where two surfaces are a few cells apart their
//!   kernels overlap and the gap acts narrower; the pass lags a fast approach, which the
//!   lubrication film corrects below about a cell (next paragraph). It costs more per particle than
//!   the volume fraction (a kernel per marker).
//!
//! **Narrow gaps.** Below the resolved range the film between two surfaces (or a surface and a
//! wall) is the lubrication correction of [`lubrication`] (scene `[lubrication]`): the film law's
//! resistance minus what the grid already resolves. On the marker surface the resolved film is
//! taken as the film law at the gap widened by `resolved_shift_cells`·h, a calibration on a sphere
//! settling onto a wall (docs/accuracy.md says which case fitted it and which validated it).
//!
//! # The other surfaces
//! **Volume fraction (`"volume-fraction"`).** Face f of component a carries the solid fraction
//! φ_f of a ball retracted to R − 0.15 h (disks) or R − 0.175 h (spheres) ([`footprint`],
//! [`default_retraction`]; a calibration on the drag of cylinder and sphere arrays averaged over
//! sub-cell positions), and the rigid velocity `U_f = J_f q`. The constraint holds on the φ-weighted
//! share of the face, `λ_f = ρf φ_f (U_f − ũ_f)/Δt`; with `A = Σ_f φ_f h^D J_fᵀ J_f` and
//! `b = Σ_f φ_f h^D J_fᵀ ũ_f` a free particle solves
//!
//! ```text
//! 𝕄 q = (𝕄 − ρf A) qⁿ + (ρs − ρf)|P| g̃ Δt + (Q_ext − Q_prev) Δt + ρf b,
//! ```
//!
//! a deviation in the mass: eq. (30)'s excess inertia (1 − ρf/ρs)𝕄 is taken as 𝕄 − ρf A, the
//! particle's inertia minus that of the discrete fictitious fluid the footprint carries, while the
//! excess weight stays analytic. 𝕄 is SPD for every ρs > 0, the update gives exactly
//! (1 − ρf/ρs) g Δt in quiescent fluid, and a particle moving with rigid fluid stays rigid. The
//! multiplier is lagged on the faces as above (λⁿ⁺¹_f = λⁿ_f + ρf φ_f (U_f − ũ_f)/Δt); faces with
//! φ < [`DEFAULT_MIN_FRACTION`] are left out, and light free particles (ρs < ρf) keep the plain
//! projection, since their explicit share of λⁿ feeds back and diverges. Its limit: at steady
//! state the body is a set of whole faces, which changes in steps as the body moves by a
//! fraction of h, so a fixed body's drag depends on where it sits in its cell and a moving
//! particle's speed on its step (`dlm run` warns when U Δt/h exceeds 0.05).
//!
//! **Sharp interface (`"interpolated"`).** Faces whose centre lies inside the ball are rigid, and
//! the first faces outside are constrained by a quadratic interpolation along the grid line
//! nearest the normal, through the surface point and the next two faces outward
//! ([`interpolated_faces`]; direct forcing after Fadlun et al., J. Comput. Phys. 161 (2000), one
//! order higher). No calibration, second order for fixed bodies; not for free particles, which
//! can diverge (`dlm run` warns).
//!
//! # Motion and what is reported
//! Fixed and prescribed particles take q from their motion and only the multiplier is computed.
//! Positions advance by the trapezoidal rule `Gⁿ⁺¹ = Gⁿ + Δt (Vⁿ + Vⁿ⁺¹)/2`, orientations by the
//! exponential map of the mean ω. The footprint is taken at Gⁿ.
//! * [`Particle::force_lambda`] `= −∫_P λ`, and the torque rows: the momentum the constraint moved
//!   into the particle this step, per unit time.
//! * [`Particle::force`] and [`Particle::torque`] `= −∫_P λ + ρf |P| dV/dt` (and its angular
//!   counterpart): the hydrodynamic force (viscous and reduced-pressure stress on ∂P), the full
//!   fluid force minus the hydrostatic buoyancy −ρf|P|g. From eq. (30):
//!   M dV/dt = (M − ρf|P|)g + F_ext + F ⇒ F = F_λ + ρf|P| dV/dt. For a fixed particle F = F_λ (the
//!   drag; in a periodic box driven by a body force f acting on the whole box, F = ρf f L^D at
//!   steady state).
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
