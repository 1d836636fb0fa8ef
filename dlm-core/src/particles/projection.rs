//! The rigid projection (the DLM step proper; equations in the module doc of `particles`):
//! footprints at Gⁿ, per-particle elimination of the rigid motion, the scatter of
//! `u_f ← ũ_f + Σ_p φ_p (U_p(x_f) − ũ_f)`, the next multiplier and the particles' new state.

use super::footprint::{FaceWeight, Interp};
use super::markers::{MarkerFootprint, marker_footprint, marker_sets};
use super::lubrication::Resistance;
use super::particle::{Motion, Particle, rotate};
use super::particle_system::{DlmInfo, ParticleError, ParticleSystem, SurfaceTreatment};
use super::rigid::{JacobianMoments, Mat6, Vec6, angular_rows, jacobian_row, join, neighbour, rigid_component, split, target_at};
use super::step_context::StepContext;
use dem_collisions::Dim;
use rayon::prelude::*;

/// Forcing passes per step of the marker surface. One: with the multiplier kept on the markers,
/// a prescribed disk's drag changed by 1.0 % between particle Courant numbers 0.06 and 0.015 with
/// one pass, by 1.9 % with two (docs/surface-study.md). The rigid solve's response to q,
/// φ̃_f J(r̃_f) per face, is that of one pass.
const MARKER_PASSES: usize = 1;

/// How a particle's constraint residual is taken after the update: already known (faces
/// wholly inside), or at its markers.
enum MarkerResidual {
    Value(f64),
    Markers(Box<MarkerFootprint>),
}

/// Per-particle result of the solve phase.
struct Solved<D: Dim> {
    q: Vec6,
    force_lambda: D::Vector,
    torque_lambda: D::AngVector,
    force: D::Vector,
    torque: D::AngVector,
}

/// The loads on one particle in the solve, besides gravity and the fluid.
struct Loads<'a, D: Dim> {
    /// External (contact) force and torque, held over the step.
    external: &'a (D::Vector, D::AngVector),
    /// Lubrication, taken implicitly.
    resistance: &'a Resistance<D>,
    /// Generalised force of the lagged multiplier the fluid already received.
    q_prev: &'a Vec6,
}

/// The numbers every particle's solve shares.
#[derive(Copy, Clone)]
struct SolveConstants {
    /// Fluid density ρf.
    rho_f: f64,
    /// Gravity.
    gravity: [f64; 3],
    /// Cell volume h^D.
    dv: f64,
    /// Step.
    dt: f64,
    /// Time at the end of the step (prescribed motions).
    time: f64,
}

impl<D: Dim> ParticleSystem<D> {
    /// The DLM/FD step on the raw face arrays `u` (component arrays as in `ctx.grid`): makes
    /// the velocity rigid in every particle and advances the particles. See [`Self::dlm_step`].
    pub fn project(&mut self, ctx: &StepContext<'_, D>, u: &mut [Vec<f64>; 3]) -> Result<DlmInfo, ParticleError> {
        let (grid, bcs, dt) = (ctx.grid, ctx.bcs, ctx.dt);
        for a in 0..D::N {
            if u[a].len() != grid.num_faces(a) {
                return Err(ParticleError::VelocityLayout { axis: a, expected: grid.num_faces(a), found: u[a].len() });
            }
        }
        let use_lag = self.lag_applied && self.incremental;
        self.lag_applied = false;
        let k = SolveConstants { rho_f: ctx.fluid.density, gravity: ctx.gravity, dv: grid.cell_volume(), dt, time: ctx.time };
        let q_prev = self.lagged_generalised_force(k.dv, use_lag);
        let markers = self.boundary == SurfaceTreatment::Markers;
        let (fps, interps, arms, solved, increments, residuals, max_sum) = if markers {
            let (fps, arms, mfps, solved, increments) = self.marker_solve(ctx, u, &q_prev, k)?;
            (fps, Vec::new(), arms, solved, increments, mfps, 0.0)
        } else {
            let (fps, interps, solved, increments, residuals, max_sum) = self.face_solve(ctx, u, &q_prev, k)?;
            (fps, interps, Vec::new(), solved, increments, residuals.into_iter().map(MarkerResidual::Value).collect(), max_sum)
        };
        let mut faces = 0;
        for (fp, inc) in fps.iter().zip(&increments) {
            faces += fp.len();
            for (f, d) in fp.iter().zip(inc) {
                u[f.axis][f.idx] += d;
            }
        }
        if (0..D::N).any(|a| bcs.is_periodic(a)) {
            for fp in &fps {
                for f in fp {
                    if f.mirror != usize::MAX {
                        u[f.axis][f.mirror] = u[f.axis][f.idx];
                    }
                }
            }
        }
        // The constraint residual: on the faces wholly inside one particle (volume fraction,
        // interpolated), at the markers the kernel reaches in full (markers), after the update.
        let uref: &[Vec<f64>; 3] = u;
        let residual = residuals
            .par_iter()
            .zip(solved.par_iter().zip(fps.par_iter()))
            .map(|(r, (s, fp))| match r {
                MarkerResidual::Value(v) => *v,
                MarkerResidual::Markers(m) => m.residual::<D>(fp, uref, |r, a| rigid_component::<D>(&s.q, a, &r)),
            })
            .reduce(|| 0.0, f64::max);
        // (The marker surface keeps its multiplier on the markers: built after the particles move.)
        let mut new_lag = if markers { vec![Vec::new(); self.particles.len()] } else { self.next_multiplier(&fps, &increments, k.rho_f, dt, use_lag) };
        // Phase 5: particle states.
        let nu = ctx.fluid.viscosity;
        let mut max_re: f64 = 0.0;
        for ((p, s), lag) in self.particles.iter_mut().zip(&solved).zip(new_lag.iter_mut()) {
            let v_old = p.velocity;
            let w_old = p.angular_velocity;
            let (v, w) = split::<D>(&s.q);
            p.velocity = v;
            p.angular_velocity = w;
            p.force_lambda = s.force_lambda;
            p.torque_lambda = s.torque_lambda;
            p.force = s.force;
            p.torque = s.torque;
            let shift = (v_old + v) * (0.5 * dt);
            p.position += shift;
            for f in lag.iter_mut() {
                for a in 0..D::N {
                    f.r[a] -= shift[a];
                }
            }
            p.orientation = rotate::<D>(p.orientation, (w_old + w) * 0.5, dt);
            for a in 0..D::N {
                if !p.position[a].is_finite() || !p.velocity[a].is_finite() {
                    return Err(ParticleError::NonFinite { id: p.id });
                }
                let lo = grid.origin[a];
                let l = grid.length(a);
                if bcs.is_periodic(a) {
                    p.position[a] = lo + (p.position[a] - lo).rem_euclid(l);
                } else if p.position[a] < lo || p.position[a] > lo + l {
                    return Err(ParticleError::ParticleLeftDomain {
                        id: p.id,
                        position: (0..D::N).map(|b| p.position[b]).collect(),
                    });
                }
            }
            if nu > 0.0 {
                max_re = max_re.max(D::norm(p.velocity) * p.diameter() / nu);
            }
        }
        for e in &mut self.external {
            *e = (D::zero(), D::AngVector::default());
        }
        for r in &mut self.resistance {
            *r = Resistance::default();
        }
        // The marker footprints go back to the spares, each with its faces of the step before.
        if markers {
            let mut spare: Vec<MarkerFootprint> = residuals.into_iter().map(|r| if let MarkerResidual::Markers(m) = r { *m } else { MarkerFootprint::default() }).collect();
            for (s, f) in spare.iter_mut().zip(std::mem::take(&mut self.footprints)) {
                s.faces = f;
            }
            self.marker_spare = spare;
        }
        if markers {
            new_lag = self.marker_multiplier(grid, bcs, k.rho_f, dt, use_lag, !self.motion_follows);
            self.motion_follows = false;
        }
        self.footprints = fps;
        self.interps = interps;
        self.marker_arms = arms;
        self.lag_spare = std::mem::replace(&mut self.lagged, new_lag);
        self.last_fluid_density = k.rho_f;
        self.max_re = self.max_re.max(max_re);
        self.max_residual = self.max_residual.max(residual);
        self.steps += 1;
        self.observe_speeds(ctx.time);
        Ok(DlmInfo {
            iterations: 1,
            constraint_residual: residual,
            faces,
            max_fraction_sum: max_sum,
            max_particle_reynolds: max_re,
        })
    }
    /// Phases 1–3 of the marker surface ([`super::markers`]): each particle's markers and their
    /// faces at Gⁿ, the smoothed velocity K ũ, the rigid solve with `A = Σ h^D φ̃ J(r_f)ᵀ J(r̃_f)`
    /// and `b = Σ h^D J(r_f)ᵀ (K ũ)_f`, and each face's increment `φ̃ J(r̃_f) q − (K ũ)_f`.
    /// Footprints of different particles may share faces; their increments add.
    #[allow(clippy::type_complexity)]
    fn marker_solve(
        &mut self,
        ctx: &StepContext<'_, D>,
        u: &[Vec<f64>; 3],
        q_prev: &[Vec6],
        k: SolveConstants,
    ) -> Result<(Vec<Vec<FaceWeight>>, Vec<Vec<[f64; 3]>>, Vec<MarkerResidual>, Vec<Solved<D>>, Vec<Vec<f64>>), ParticleError> {
        let (grid, bcs) = (ctx.grid, ctx.bcs);
        let (h, dv, samples) = (grid.h, k.dv, self.interior_samples());
        let (ra, rb) = (self.retraction, self.marker_curvature);
        let mut interior = std::mem::take(&mut self.interior);
        interior.resize_with(self.particles.len(), || None);
        let mut cache = std::mem::take(&mut self.marker_cache);
        cache.resize_with(self.particles.len(), || None);
        #[allow(clippy::type_complexity)]
        let sets = marker_sets::<D>(self.particles.iter().map(|p| p.radius), h, (ra, rb));
        let out: Vec<Result<(MarkerFootprint, Solved<D>, (Vec<f64>, Vec<f64>)), ParticleError>> = self
            .particles
            .par_iter()
            .zip(self.external.par_iter().zip(q_prev.par_iter().zip(sets.par_iter())))
            .zip(self.resistance.par_iter().zip(interior.into_par_iter().zip(cache.into_par_iter())))
            .map(|((p, (external, (q_prev, set))), (resistance, (interior, cached)))| {
                let center = p.position_xyz();
                let mfp = match cached {
                    Some((key, mfp)) if key == center.map(f64::to_bits) => mfp,
                    _ => marker_footprint(grid, bcs, center, set),
                };
                if mfp.faces.is_empty() {
                    return Err(ParticleError::DegenerateFootprint { id: p.id });
                }
                // The increment is linear in ũ and q: d = t_u + Σ_k q_k t_k. With one pass the
                // response to q is the spread rigid motion, t_f = φ̃_f J(r̃_f), and μ's response on
                // a kept (marker, component) row is J(r_l) (both known without a kernel pass).
                let local: Vec<f64> = mfp.faces.iter().map(|f| u[f.axis][f.idx]).collect();
                let (t_u, mu_u) = mfp.passes::<D>(local, MARKER_PASSES, dv, |_, _| 0.0);
                let s = marker_rigid_solve(p, &mfp, &t_u, u, Loads { external, resistance, q_prev }, k, grid, bcs, samples, interior)?;
                let inc = t_u.iter().zip(mfp.faces.iter().zip(&mfp.arm)).map(|(tu, (f, arm))| tu + f.phi * rigid_component::<D>(&s.q, f.axis, arm)).collect();
                let mu: Vec<f64> = mu_u
                    .iter()
                    .enumerate()
                    .map(|(i, m)| {
                        let (l, a) = (i / D::N, i % D::N);
                        if mfp.is_kept::<D>(l, a) { m + rigid_component::<D>(&s.q, a, &mfp.markers[l].r) } else { *m }
                    })
                    .collect();
                Ok((mfp, s, (inc, mu)))
            })
            .collect();
        let mut fps = Vec::with_capacity(out.len());
        let mut arms = Vec::with_capacity(out.len());
        let mut res = Vec::with_capacity(out.len());
        let mut solved = Vec::with_capacity(out.len());
        let mut incs = Vec::with_capacity(out.len());
        let mut mus = Vec::with_capacity(out.len());
        for o in out {
            let (mut mfp, s, (inc, mu)) = o?;
            fps.push(std::mem::take(&mut mfp.faces));
            arms.push(std::mem::take(&mut mfp.arm));
            res.push(MarkerResidual::Markers(Box::new(mfp)));
            solved.push(s);
            incs.push(inc);
            mus.push(mu);
        }
        self.marker_mu = mus;
        Ok((fps, arms, res, solved, incs))
    }

    /// Phases 1–3 of the volume-fraction and interpolated surfaces: footprints at Gⁿ, faces shared
    /// by several footprints scaled, the per-particle solves, and each face's increment
    /// φ (target − ũ), with the residual on the faces wholly inside one particle.
    #[allow(clippy::type_complexity)]
    fn face_solve(&mut self, ctx: &StepContext<'_, D>, u: &[Vec<f64>; 3], q_prev: &[Vec6], k: SolveConstants) -> Result<(Vec<Vec<FaceWeight>>, Vec<Vec<Interp>>, Vec<Solved<D>>, Vec<Vec<f64>>, Vec<f64>, f64), ParticleError> {
        let (grid, bcs) = (ctx.grid, ctx.bcs);
        // Phase 1 (parallel over particles): footprints at the current positions Gⁿ.
        let (mut fps, interps) = self.step_footprints(grid, bcs);
        // Phase 2 (sequential, O(footprint)): faces shared by several footprints scaled to Σ φ ≤ 1.
        let max_sum = self.share_faces(grid, bcs, &mut fps);
        // Phase 3 (parallel over particles): eliminate the rigid motion per particle.
        let uref = u;
        let solved: Vec<Result<Solved<D>, ParticleError>> = self
            .particles
            .par_iter()
            .zip(fps.par_iter().zip(interps.par_iter()))
            .zip(self.external.par_iter().zip(q_prev.par_iter()))
            .zip(self.resistance.par_iter())
            .map(|(((p, (fp, it)), (external, q_prev)), resistance)| solve_one(p, fp, it, uref, Loads { external, resistance, q_prev }, k))
            .collect();
        let solved: Vec<Solved<D>> = solved.into_iter().collect::<Result<_, _>>()?;
        // Phase 4 (sequential, fixed order): u_f ← ũ_f + Σ_p φ_p (U_p(x_f) − ũ_f). All increments
        // are taken against ũ, so the order of particles does not matter beyond rounding, and
        // the fixed order makes it reproducible.
        // The rigidity residual is taken on the faces wholly inside one particle (φ = 1 after
        // the scaling, so no other particle adds to them): there u = ũ + (U − ũ) exactly as the
        // scatter below forms it.
        let (increments, residuals): (Vec<Vec<f64>>, Vec<f64>) = fps
            .par_iter()
            .zip(solved.par_iter().zip(interps.par_iter()))
            .map(|(fp, (s, it))| {
                let mut res: f64 = 0.0;
                let inc = fp
                    .iter()
                    .enumerate()
                    .map(|(k, f)| {
                        let (rigid, ut) = (target_at::<D>(&s.q, f, it.get(k), uref), uref[f.axis][f.idx]);
                        let d = f.phi * (rigid - ut);
                        if f.phi >= 1.0 {
                            res = res.max((ut + d - rigid).abs());
                        }
                        d
                    })
                    .collect();
                (inc, res)
            })
            .unzip();
        Ok((fps, interps, solved, increments, residuals, max_sum))
    }
}

/// Rigid projection of one particle: build A = Σ_f φ_f h^D J_fᵀJ_f and b = Σ_f φ_f h^D J_fᵀ ũ_f,
/// solve `[(1 − ρf/ρs)𝕄 + ρf A] q = (1 − ρf/ρs)𝕄(qⁿ + g̃Δt) + Q_ext Δt + ρf b` for a free
/// particle (q given otherwise), and return the multiplier's force `−(ρf/Δt)(A q − b)`.
fn solve_one<D: Dim>(p: &Particle<D>, fp: &[FaceWeight], interp: &[Interp], u: &[Vec<f64>; 3], loads: Loads<'_, D>, k: SolveConstants) -> Result<Solved<D>, ParticleError> {
    let dv = k.dv;
    let nq = D::N + angular_rows(D::N);
    let mut a_mat = Mat6::zeros();
    let mut b = Vec6::zeros();
    for (k, f) in fp.iter().enumerate() {
        let j = jacobian_row::<D>(f);
        let w = f.phi * dv;
        // The constraint's rigid part J' q and its fluid part: J' = J_f, ũ_f for a plain face;
        // J' = J_f − c J_nb, ũ_f − c ũ_nb for an interpolated one (the target is J' q + c ũ_nb).
        let (mut jp, mut uf) = (j, u[f.axis][f.idx]);
        if let Some(it) = interp.get(k) {
            for (c, nb, r_nb) in it.terms() {
                jp -= jacobian_row::<D>(&neighbour(f, nb, r_nb)) * c;
                uf -= c * u[f.axis][nb];
            }
        }
        for r in 0..nq {
            if j[r] == 0.0 {
                continue;
            }
            b[r] += w * j[r] * uf;
            for c in 0..nq {
                a_mat[(r, c)] += w * j[r] * jp[c];
            }
        }
    }
    solve_rigid(p, a_mat, b, loads, k)
}

/// The rigid solve of one particle given its footprint sums A and b (see [`solve_one`]).
fn solve_rigid<D: Dim>(p: &Particle<D>, a_mat: Mat6, b: Vec6, loads: Loads<'_, D>, k: SolveConstants) -> Result<Solved<D>, ParticleError> {
    let SolveConstants { rho_f, dt, time, .. } = k;
    let q_prev = loads.q_prev;
    let nq = D::N + angular_rows(D::N);
    let q = match &p.motion {
        Motion::Fixed | Motion::Prescribed(_) => given_motion(p, time),
        Motion::Free => {
            // Eq. (30) with the particle's excess inertia taken over the *discrete* fictitious
            // fluid, 𝕄 − ρf A (so particle + footprint fluid carry exactly 𝕄), and the
            // analytic excess weight (ρs − ρf)|P| g (see the module doc):
            // 𝕄 q = (𝕄 − ρf A) qⁿ + (ρs − ρf)|P| g̃ Δt + (Q_ext − Q_prev) Δt + ρf b.
            let qn = join::<D>(p.velocity, p.angular_velocity);
            let qext = join::<D>(loads.external.0, loads.external.1);
            let mut lhs = Mat6::zeros();
            let mut rhs = b * rho_f - a_mat * qn * rho_f + (qext - q_prev) * dt;
            add_particle_terms(p, qn, &loads, k, &mut lhs, &mut rhs);
            let Some(ch) = lhs.cholesky() else {
                return Err(ParticleError::DegenerateFootprint { id: p.id });
            };
            ch.solve(&rhs)
        }
    };
    let fl = (a_mat * q - b) * (-rho_f / dt) - q_prev;
    let (force_lambda, torque_lambda) = split::<D>(&fl);
    // Hydrodynamic force: F_λ + ρf (|P|, I/ρs) (q − qⁿ)/Δt (the fictitious fluid's inertia
    // inside P, eq. 30).
    let qn = join::<D>(p.velocity, p.angular_velocity);
    let mut inner = Vec6::zeros();
    for r in 0..nq {
        let m = if r < D::N { p.volume() } else { D::ball_inertia_per_density(p.radius) };
        inner[r] = rho_f * m * (q[r] - qn[r]) / dt;
    }
    let (force, torque) = split::<D>(&(fl + inner));
    Ok(Solved { q, force_lambda, torque_lambda, force, torque })
}

/// The rigid solve of one particle on the marker surface. With only the surface forced, the fluid
/// inside the particle is free, and the particle's momentum balance takes the fluid's own
/// momentum inside P from the grid (Kempe & Fröhlich, J. Comput. Phys. 231 (2012); Breugem,
/// J. Comput. Phys. 231 (2012)):
///
/// ```text
/// ρs |P| (q − qⁿ) = (ρs − ρf)|P| g̃ Δt + (Q_ext − Q_prev) Δt − ρf (A q − b) + ρf (I_P(uⁿ⁺¹) − I_P(uⁿ)),
/// ```
///
/// with `I_P(u) = Σ_f φ^P_f h^D J_fᵀ u_f` the rigid-body moments of the fluid in the ball P (its
/// solid fraction φ^P, radius R), `uⁿ⁺¹ = ũ + d(q)` (so `I_P(uⁿ⁺¹) = I_P(ũ) + C q − e`,
/// implicit), and `I_P(uⁿ)` observed before the fluid step ([`ParticleSystem::observe_interior`],
/// the same footprint), or else taken as the fluid inside moving rigidly with qⁿ, `M_P qⁿ`,
/// `M_P = Σ φ^P h^D J_fᵀ J_f`.
#[allow(clippy::too_many_arguments)]
fn marker_rigid_solve<D: Dim>(
    p: &Particle<D>,
    mfp: &MarkerFootprint,
    t_u: &[f64],
    u: &[Vec<f64>; 3],
    loads: Loads<'_, D>,
    k: SolveConstants,
    grid: &crate::grid::MacGrid<D>,
    bcs: &crate::grid::Boundaries,
    samples: usize,
    interior: Option<super::particle_system::Interior>,
) -> Result<Solved<D>, ParticleError> {
    let SolveConstants { rho_f, dv, dt, time, .. } = k;
    let q_prev = loads.q_prev;
    let center = p.position_xyz();
    let (ball, before) = match interior {
        Some(i) if i.center == center.map(f64::to_bits) => (i.footprint, Some(i.moments)),
        _ => (super::footprint::ball_footprint(grid, bcs, center, p.radius, samples), None),
    };
    let mut inside: Vec<((usize, usize), f64)> = ball.iter().map(|f| ((f.axis, f.idx), f.phi)).collect();
    if !inside.is_sorted_by_key(|e| e.0) {
        inside.sort_unstable_by_key(|e| e.0);
    }
    // I_P(ũ) and M_P over the ball's faces; C and e over the marker faces inside it.
    let (mut ip, mut mp) = (JacobianMoments::default(), JacobianMoments::default());
    for f in &ball {
        let w = f.phi * dv;
        ip.add_vector(f.axis, w * u[f.axis][f.idx], &f.r);
        // (M_P only stands in for I_P(uⁿ) when that was not observed.)
        if before.is_none() {
            mp.add_pair(f.axis, w, &f.r, &f.r);
        }
    }
    // With d = t_u + Σ_k q_k t_k on the marker faces (t_f = φ̃_f J(r̃_f)): the fluid gains
    // ρf (A q − b) over all of them, and its part inside P is C q − e. The ball's fraction of
    // each marker face is found by walking both lists in their (axis, index) order, with a
    // search where the marker faces' order wraps (periodic axes).
    let (mut am, mut cm) = (JacobianMoments::default(), JacobianMoments::default());
    let mut cursor = 0;
    let mut last = (0, 0);
    for ((f, arm), tu) in mfp.faces.iter().zip(&mfp.arm).zip(t_u) {
        let key = (f.axis, f.idx);
        if key < last {
            cursor = inside.partition_point(|e| e.0 < key);
        } else {
            while cursor < inside.len() && inside[cursor].0 < key {
                cursor += 1;
            }
        }
        last = key;
        let phi_p = if cursor < inside.len() && inside[cursor].0 == key { inside[cursor].1 } else { 0.0 };
        am.add_vector(f.axis, -dv * tu, &f.r);
        am.add_pair(f.axis, dv * f.phi, &f.r, arm);
        if phi_p > 0.0 {
            cm.add_vector(f.axis, -phi_p * dv * tu, &f.r);
            cm.add_pair(f.axis, phi_p * dv * f.phi, &f.r, arm);
        }
    }
    let (ip, mp) = (ip.vector::<D>(), mp.matrix::<D>());
    let (a_mat, b, c_mat, e) = (am.matrix::<D>(), am.vector::<D>(), cm.matrix::<D>(), cm.vector::<D>());
    let qn = join::<D>(p.velocity, p.angular_velocity);
    // I_P(uⁿ): observed before the fluid step, or the fluid inside moving rigidly with qⁿ.
    let before = before.unwrap_or(mp * qn);
    let q = match &p.motion {
        Motion::Fixed | Motion::Prescribed(_) => given_motion(p, time),
        Motion::Free => {
            let qext = join::<D>(loads.external.0, loads.external.1);
            let mut lhs = (a_mat - c_mat) * rho_f;
            let mut rhs = (b - e + ip - before) * rho_f + (qext - q_prev) * dt;
            add_particle_terms(p, qn, &loads, k, &mut lhs, &mut rhs);
            match lhs.lu().solve(&rhs) {
                Some(q) => q,
                None => return Err(ParticleError::DegenerateFootprint { id: p.id }),
            }
        }
    };
    let fl = (a_mat * q - b) * (-rho_f / dt) - q_prev;
    let (force_lambda, torque_lambda) = split::<D>(&fl);
    let inner = (ip + c_mat * q - e - before) * (rho_f / dt);
    let (force, torque) = split::<D>(&(fl + inner));
    Ok(Solved { q, force_lambda, torque_lambda, force, torque })
}

/// The particle's own terms of a free particle's system: its inertia 𝕄 on the diagonal with
/// `𝕄 qⁿ` and the excess weight `(ρs − ρf)|P| g Δt` on the right, the lubrication resistance
/// taken implicitly (F = f − C V), and an identity on the unused rows (beyond D + 1 in 2D) so
/// the 6 × 6 solve is regular.
fn add_particle_terms<D: Dim>(p: &Particle<D>, qn: Vec6, loads: &Loads<'_, D>, k: SolveConstants, lhs: &mut Mat6, rhs: &mut Vec6) {
    let SolveConstants { rho_f, gravity, dt, .. } = k;
    let nq = D::N + angular_rows(D::N);
    for r in 0..nq {
        let (m, g) = if r < D::N { (p.mass(), gravity[r]) } else { (p.inertia(), 0.0) };
        lhs[(r, r)] += m;
        rhs[r] += m * qn[r] + (p.density - rho_f) * p.volume() * g * dt;
    }
    let res = loads.resistance;
    for r in 0..D::N {
        for c in 0..D::N {
            lhs[(r, c)] += res.matrix[r][c] * dt;
        }
        rhs[r] += res.force[r] * dt;
    }
    for r in nq..6 {
        for c in 0..6 {
            lhs[(r, c)] = 0.0;
            lhs[(c, r)] = 0.0;
        }
        lhs[(r, r)] = 1.0;
        rhs[r] = 0.0;
    }
}

/// The generalised velocity of a fixed (zero) or prescribed particle at `time`.
fn given_motion<D: Dim>(p: &Particle<D>, time: f64) -> Vec6 {
    match &p.motion {
        Motion::Prescribed(m) => {
            let (v, w) = m.at::<D>(time);
            join::<D>(v, w)
        }
        _ => Vec6::zeros(),
    }
}
