//! The correction to the DEM's actual motion: after DEM sub-steps re-integrated the particles
//! from the start of the step, the fluid on the step's footprint and the lagged multiplier
//! follow the motion the particles actually took (scene `dem.coupling = "actual-motion"`).

use super::particle_system::{ParticleError, ParticleSystem};
use super::rigid::{join, neighbour, rigid_at, rigid_component};
use super::step_context::StepContext;
use dem_collisions::{Dim, minimum_image};
use rayon::prelude::*;

impl<D: Dim> ParticleSystem<D> {
    /// Replace the motion the last [`Self::dlm_step`] gave the particles by the motion they
    /// actually took (for example after contact sub-steps re-integrated them from the same
    /// start), and make the fluid and the lagged multiplier agree with it.
    ///
    /// `actual[i]` is particle i's (position, velocity, angular velocity) at the end of the step;
    /// `start_positions[i]` its centre Gⁿ at the start. On the step's footprint (drawn at Gⁿ, the
    /// one the DLM step constrained) every face gets `u_f += φ_f (U_act(x_f) − U_dlm(x_f))`, so
    /// `u_f = ũ_f + Σ_p φ_p (U_p,act − ũ_f)` exactly as if the DLM step had produced the actual
    /// motion, and the multiplier kept for the next step gets the same increment,
    /// `λ_f += ρf φ_f (U_act − U_dlm)/Δt`: λⁿ⁺¹ = λⁿ + ρf φ (U_act − ũ)/Δt. The lagged lever arms
    /// are re-based on the actual centre.
    ///
    /// Why the multiplier matters: a particle held up by contacts "falls" for one Δt in every
    /// DLM step (which runs without the contact force) and is then put back by the contacts. If
    /// λ kept the trial fall, it would grow each step until the fluid inside the footprint is
    /// driven down at the trial speed in every fluid step, and the pressure that resists that
    /// forcing in a dense bed pushes the particles up (measured: about a third of a resting
    /// bed's excess weight, and a jitter of 0.3 cm/s in scenes/stability/resting-bed.toml).
    pub fn apply_actual_motion(
        &mut self,
        ctx: &StepContext<'_, D>,
        u: &mut [Vec<f64>; 3],
        start_positions: &[D::Vector],
        actual: &[(D::Vector, D::Vector, D::AngVector)],
    ) -> Result<(), ParticleError> {
        let (grid, bcs, dt) = (ctx.grid, ctx.bcs, ctx.dt);
        let n = self.particles.len();
        if actual.len() != n || start_positions.len() != n {
            return Err(ParticleError::ExternalForceCount { expected: n, found: actual.len().min(start_positions.len()) });
        }
        if self.footprints.len() != n {
            // No DLM step yet: nothing to correct but the state.
            for (p, a) in self.particles.iter_mut().zip(actual) {
                (p.position, p.velocity, p.angular_velocity) = *a;
            }
            return Ok(());
        }
        let rho_f = self.last_fluid_density;
        let periodic: Vec<bool> = (0..D::N).map(|a| bcs.is_periodic(a)).collect();
        let lengths: Vec<f64> = (0..D::N).map(|a| grid.length(a)).collect();
        // Per particle (parallel): the velocity change on each footprint face.
        // (Interpolated faces: the target J'q + c ũ_nb changes by J'(q_act − q_dlm).)
        let no_interp = Vec::new();
        let no_arms = Vec::new();
        let changes: Vec<Vec<f64>> = self
            .particles
            .par_iter()
            .enumerate()
            .zip(self.footprints.par_iter())
            .zip(actual.par_iter())
            .map(|(((i, p), fp), a)| {
                let q_dlm = join::<D>(p.velocity, p.angular_velocity);
                let q_act = join::<D>(a.1, a.2);
                if q_dlm == q_act {
                    return Vec::new();
                }
                let dq = q_act - q_dlm;
                let it = self.interps.get(i).unwrap_or(&no_interp);
                let arms = self.marker_arms.get(i).unwrap_or(&no_arms);
                fp.iter()
                    .enumerate()
                    .map(|(k, f)| {
                        // (Marker faces: the rigid part φ̃ J(r̃_f) q, at the mean marker arm.)
                        let mut d = match arms.get(k) {
                            Some(arm) => rigid_component::<D>(&dq, f.axis, arm),
                            None => rigid_at::<D>(&dq, f),
                        };
                        if let Some(it) = it.get(k) {
                            for (c, nb, r_nb) in it.terms() {
                                d -= c * rigid_at::<D>(&dq, &neighbour(f, nb, r_nb));
                            }
                        }
                        f.phi * d
                    })
                    .collect()
            })
            .collect();
        // Scatter in the fixed particle order (reproducible), then the periodic duplicates.
        for (fp, ch) in self.footprints.iter().zip(&changes) {
            for (f, d) in fp.iter().zip(ch) {
                u[f.axis][f.idx] += d;
            }
        }
        if periodic.iter().any(|p| *p) {
            for (fp, ch) in self.footprints.iter().zip(&changes) {
                if ch.is_empty() {
                    continue;
                }
                for f in fp {
                    if f.mirror != usize::MAX {
                        u[f.axis][f.mirror] = u[f.axis][f.idx];
                    }
                }
            }
        }
        // The lagged multiplier (same faces, same order as the footprint when kept) and its
        // lever arms, from the actual centre: r = x_f − Gⁿ⁺¹ = (x_f − Gⁿ) − (Gⁿ⁺¹ − Gⁿ).
        self.lagged
            .par_iter_mut()
            .zip(self.footprints.par_iter())
            .zip(changes.par_iter().zip(start_positions.par_iter().zip(actual.par_iter())))
            .for_each(|((lag, fp), (ch, (g0, a)))| {
                if lag.len() != fp.len() {
                    return;
                }
                let mut shift = [0.0; 3];
                for b in 0..D::N {
                    let mut s = a.0[b] - g0[b];
                    if periodic[b] {
                        s = minimum_image(s, lengths[b]);
                    }
                    shift[b] = s;
                }
                for (k, (l, f)) in lag.iter_mut().zip(fp).enumerate() {
                    if let Some(d) = ch.get(k) {
                        l.lambda += rho_f * d / dt;
                    }
                    for b in 0..D::N {
                        l.r[b] = f.r[b] - shift[b];
                    }
                }
            });
        // The marker surface: the multiplier on the markers takes the same increment,
        // λ_l += ρf (U_act − U_dlm)(r_l)/Δt, and is spread again at the actual positions.
        let markers = self.boundary == super::particle_system::SurfaceTreatment::Markers;
        if markers {
            let sets = super::markers::marker_sets::<D>(self.particles.iter().map(|p| p.radius), grid.h, (self.retraction, self.marker_curvature));
            self.marker_lag.par_iter_mut().zip(self.particles.par_iter().zip(actual.par_iter().zip(sets.par_iter()))).for_each(|(lam, (p, (a, mk)))| {
                if lam.is_empty() {
                    return;
                }
                let dq = join::<D>(a.1, a.2) - join::<D>(p.velocity, p.angular_velocity);
                for (l, m) in mk.iter().enumerate() {
                    for c in 0..D::N {
                        if let Some(x) = lam.get_mut(l * D::N + c) {
                            *x += rho_f * rigid_component::<D>(&dq, c, &m.r) / dt;
                        }
                    }
                }
            });
        }
        for (p, a) in self.particles.iter_mut().zip(actual) {
            (p.position, p.velocity, p.angular_velocity) = *a;
        }
        self.respread_marker_lag(grid, bcs);
        Ok(())
    }
}
