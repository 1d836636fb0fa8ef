//! The particle stages of one step, after the fluid step has produced ũ at tⁿ⁺¹:
//!
//! 1. [`contacts`]: contact forces at the start of the step (dem-collisions), from the
//!    particles' state at tⁿ. Without `[dem]` they are held over the step as an external load of
//!    the DLM step; with `[dem]` and active contacts the DLM step runs without them and the
//!    DEM sub-steps below re-integrate the particles instead.
//! 2. [`lubrication`]: the film resistance below the resolved gap (`[lubrication]`), taken
//!    implicitly in the DLM step.
//! 3. [`projection`]: the DLM/FD rigid projection ([`ParticleSystem::dlm_step`]): the fluid
//!    made rigid inside each particle, the particles advanced to tⁿ⁺¹, the multiplier kept.
//! 4. [`sub_steps`]: with `[dem]` and active contacts, the particles re-integrated from tⁿ by
//!    DEM sub-steps under the hydrodynamic force of the DLM step, held constant (its `force`
//!    excludes the hydrostatic buoyancy, which is added since the DEM stepper applies M g).
//! 5. [`follow_motion`]: after the sub-steps, the fictitious fluid inside each particle moves
//!    with it (`dem.coupling`): on the step's footprint with the multiplier following
//!    ("actual-motion"), or re-imposed at the new positions ("trial-motion").
//!
//! The particle state moves forward once: the DEM particle set is filled from the state at tⁿ
//! by the contact stage and is what the sub-steps advance; the centres at tⁿ that the last
//! stage needs are kept as a named value, [`StepStart`]. Each stage is one function of the
//! [`StepContext`] and the state it changes, returning what it did; the simulation loop
//! (`sim::Simulation::step`) calls them in this order and times each call once ([`Stage`]).

use crate::fluid::VelocityField;
use crate::particles::{DlmInfo, Lubrication, ParticleError, ParticleSystem};
use dem_collisions::{AdvanceInfo, ContactForces, ContactModel, DemError, DemStepper, Dim, ExternalLoads, ParticleSet, SubStepCoupling, Walls};

pub use crate::particles::StepContext;

/// The stages of a whole step, fluid and particles, as they are timed in `summary.json`
/// (`stages`, seconds summed over the run); each is timed once around its call, so the times are
/// disjoint and add up to the time spent in steps.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The CFL number before the step, the end-of-step scans, the particle diagnostics.
    Guards,
    /// Fluid: advection and the explicit right-hand side (with the multiplier's face forcing).
    Advection,
    /// Fluid: the viscous (Crank–Nicolson) solves.
    Viscous,
    /// Fluid: the pressure projection.
    Projection,
    /// Particles: contact forces at the start of the step.
    Contacts,
    /// Particles: lubrication resistances.
    Lubrication,
    /// Particles: the DLM/FD rigid projection (and the handover of the lagged multiplier to the
    /// fluid before the fluid step).
    Dlm,
    /// Particles: DEM sub-steps.
    SubSteps,
    /// Particles: the fluid (and multiplier) following the sub-stepped motion.
    FollowMotion,
}

impl Stage {
    /// The key in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Guards => "guards",
            Stage::Advection => "advection",
            Stage::Viscous => "viscous",
            Stage::Projection => "projection",
            Stage::Contacts => "contacts",
            Stage::Lubrication => "lubrication",
            Stage::Dlm => "dlm",
            Stage::SubSteps => "dem",
            Stage::FollowMotion => "follow-motion",
        }
    }
}

/// A particle stage that failed.
#[derive(Debug, thiserror::Error)]
pub enum CouplingError {
    /// Two particles (or a particle and a wall) overlap beyond the collision model's bound.
    #[error("particle {id} and {partner}: overlap {ratio:.3} of the radius > limit {limit}")]
    ExcessiveOverlap {
        /// First particle's id.
        id: usize,
        /// The other particle or the wall.
        partner: String,
        /// Overlap / radius.
        ratio: f64,
        /// Allowed.
        limit: f64,
    },
    /// The DLM step or a particle hook failed.
    #[error(transparent)]
    Particles(#[from] ParticleError),
    /// The DEM sub-steps failed (a particle left the box, a non-finite state, a bad input).
    #[error("DEM sub-steps failed: {0}")]
    Dem(#[source] DemError),
}

/// The collision model applied in the particle stages (forces at the start of the step, held
/// over the step, or DEM sub-steps; see the module doc).
pub struct Contacts<D: Dim> {
    /// The force law.
    pub model: ContactModel,
    /// The box as contact walls (periodic axes wrap).
    pub walls: Walls<D>,
    /// Overlap / radius beyond which the run stops.
    pub max_overlap_ratio: f64,
    /// DEM sub-stepping while contacts are active (scene `[dem]`), else `None`.
    pub stepper: Option<DemStepper<D>>,
    /// Lubrication correction below the resolved gap (scene `[lubrication]`), else `None`.
    pub lubrication: Option<Lubrication>,
    /// Contact forces (and the tangential history of the force law).
    pub(crate) forces: ContactForces<D>,
    /// The particles as the DEM sees them: filled from the state at tⁿ by [`contacts`],
    /// advanced by [`sub_steps`].
    pub(crate) set: ParticleSet<D>,
    /// With `[dem]`: what the fluid and the multiplier follow after the sub-steps.
    pub(crate) coupling: SubStepCoupling,
}

impl<D: Dim> Contacts<D> {
    /// Refill the DEM particle set from the particles' current state.
    fn load(&mut self, p: &ParticleSystem<D>) {
        let s = &mut self.set;
        s.position.clear();
        s.velocity.clear();
        s.omega.clear();
        s.radius.clear();
        s.mass.clear();
        s.inertia.clear();
        for q in &p.particles {
            s.push_ball(q.position, q.velocity, q.radius, q.density);
            *s.omega.last_mut().expect("pushed") = q.angular_velocity;
        }
    }
}

/// The particles' centres at the start of the step, tⁿ (kept when DEM sub-steps will follow).
pub struct StepStart<D: Dim> {
    /// Centre Gⁿ of each particle, in id order.
    pub positions: Vec<D::Vector>,
}

impl<D: Dim> StepStart<D> {
    /// The centres of `p` now.
    pub fn of(p: &ParticleSystem<D>) -> Self {
        Self { positions: p.particles.iter().map(|q| q.position).collect() }
    }
}

/// What the contact stage found.
#[derive(Copy, Clone, Debug, Default)]
pub struct ContactStageInfo {
    /// Interacting pairs and particle–wall contacts.
    pub contacts: usize,
    /// The largest overlap / radius (None: nothing overlaps).
    pub max_overlap_ratio: Option<f64>,
    /// Whether DEM sub-steps re-integrate this step (`[dem]` and at least one contact).
    pub sub_steps: bool,
}

/// Stage 1: contact forces at tⁿ. Fills the DEM set from the particles' state; without `[dem]`
/// hands the forces to the DLM step as external loads.
pub fn contacts<D: Dim>(ctx: &StepContext<'_, D>, p: &mut ParticleSystem<D>, c: &mut Contacts<D>) -> Result<ContactStageInfo, CouplingError> {
    c.load(p);
    let info = c.forces.compute(&c.model, &c.set, &c.walls, ctx.dt);
    if let Some(o) = info.max_overlap
        && o.ratio > c.max_overlap_ratio
    {
        return Err(CouplingError::ExcessiveOverlap { id: p.particles[o.i].id, partner: format!("{:?}", o.j), ratio: o.ratio, limit: c.max_overlap_ratio });
    }
    if c.stepper.is_none() {
        let ext: Vec<_> = c.forces.force.iter().zip(&c.forces.torque).map(|(f, t)| (*f, *t)).collect();
        p.set_external_forces(&ext)?;
    }
    Ok(ContactStageInfo { contacts: info.contacts, max_overlap_ratio: info.max_overlap.map(|o| o.ratio), sub_steps: c.stepper.is_some() && info.contacts > 0 })
}

/// What the lubrication stage found.
#[derive(Copy, Clone, Debug, Default)]
pub struct LubricationInfo {
    /// Pair and wall films active.
    pub active: usize,
    /// Largest resistance coefficient used.
    pub max_coefficient: f64,
}

/// Stage 2: lubrication resistances at tⁿ, for the DLM step (nothing without `[lubrication]`).
pub fn lubrication<D: Dim>(p: &mut ParticleSystem<D>, c: &mut Contacts<D>) -> Result<LubricationInfo, CouplingError> {
    let Some(l) = c.lubrication.as_mut() else {
        return Ok(LubricationInfo::default());
    };
    let r = l.resistances(&p.particles, &c.walls);
    p.set_resistances(&r)?;
    Ok(LubricationInfo { active: l.active, max_coefficient: l.max_coefficient })
}

/// Stage 3: the DLM/FD rigid projection of ũ in `vel`, advancing the particles to tⁿ⁺¹.
pub fn projection<D: Dim>(ctx: &StepContext<'_, D>, p: &mut ParticleSystem<D>, vel: &mut VelocityField) -> Result<DlmInfo, CouplingError> {
    Ok(p.dlm_step(ctx, vel)?)
}

/// Stage 4: DEM sub-steps from the state at tⁿ (the DEM set as [`contacts`] filled it) under
/// the hydrodynamic loads of the DLM step, held constant.
pub fn sub_steps<D: Dim>(ctx: &StepContext<'_, D>, p: &ParticleSystem<D>, c: &mut Contacts<D>) -> Result<AdvanceInfo, CouplingError> {
    // The DLM step's `force` excludes the hydrostatic buoyancy, which is added here since the
    // DEM stepper applies M g.
    let rho_f = ctx.fluid.density;
    let g = ctx.gravity_vector();
    let force: Vec<D::Vector> = p.particles.iter().map(|q| q.force - g * (rho_f * D::ball_volume(q.radius))).collect();
    let torque: Vec<D::AngVector> = p.particles.iter().map(|q| q.torque).collect();
    let stepper = c.stepper.as_mut().expect("sub-stepping configured");
    stepper.advance(&mut c.set, ExternalLoads { force: &force, torque: &torque }, ctx.dt).map_err(|e| match e {
        DemError::ExcessiveOverlap { i, j, ratio, limit, .. } => CouplingError::ExcessiveOverlap { id: p.particles[i].id, partner: format!("{j:?}"), ratio, limit },
        other => CouplingError::Dem(other),
    })
}

/// Stage 5: the particles take the sub-stepped motion (free ones; the others keep the DLM
/// step's), and the fictitious fluid inside each moves with it, so that the next DLM step does
/// not read the pre-contact momentum back from it: with "actual-motion" on the step's footprint
/// together with the lagged multiplier ([`ParticleSystem::apply_actual_motion`]), with
/// "trial-motion" on the footprint at the new positions (the multiplier keeps the DLM step's).
pub fn follow_motion<D: Dim>(ctx: &StepContext<'_, D>, p: &mut ParticleSystem<D>, c: &Contacts<D>, start: &StepStart<D>, vel: &mut VelocityField) -> Result<(), CouplingError> {
    let s = &c.set;
    let actual: Vec<_> = p
        .particles
        .iter()
        .enumerate()
        .map(|(i, q)| if q.motion.is_free() { (s.position[i], s.velocity[i], s.omega[i]) } else { (q.position, q.velocity, q.angular_velocity) })
        .collect();
    match c.coupling {
        SubStepCoupling::ActualMotion => p.apply_actual_motion(ctx, &mut vel.u, &start.positions, &actual)?,
        SubStepCoupling::TrialMotion => {
            for (q, a) in p.particles.iter_mut().zip(&actual) {
                (q.position, q.velocity, q.angular_velocity) = *a;
            }
            p.impose_rigid_velocity(ctx.grid, ctx.bcs, &mut vel.u);
            p.respread_marker_lag(ctx.grid, ctx.bcs);
        }
    }
    p.observe_speeds(ctx.time);
    Ok(())
}
