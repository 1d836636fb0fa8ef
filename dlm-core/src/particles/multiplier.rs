//! The lagged multiplier of the incremental scheme (module doc of `particles`): the λⁿ each
//! particle kept from the step before, handed to the fluid as a face forcing before the next
//! fluid step, read back as the generalised force the fluid already received, and updated from
//! the projection's increments, λⁿ⁺¹_f = λⁿ_f + ρf φ_f (U_f − ũ_f)/Δt.

use super::footprint::FaceWeight;
use super::markers::MarkerFootprint;
use super::particle::Particle;
use super::particle_system::ParticleSystem;
use super::rigid::{Vec6, jacobian_row};
use crate::grid::MacGrid;
use dem_collisions::Dim;
use rayon::prelude::*;

/// One face of a particle's multiplier from the previous step.
#[derive(Copy, Clone, Debug, PartialEq)]
pub(super) struct LagFace {
    /// Velocity component (face normal).
    pub(super) axis: usize,
    /// Flat face index.
    pub(super) idx: usize,
    /// The periodic duplicate of the face (`usize::MAX`: none).
    pub(super) mirror: usize,
    /// Lever arm from the particle's *current* centre.
    pub(super) r: [f64; 3],
    /// Multiplier λ (force per volume on the fluid).
    pub(super) lambda: f64,
}

impl<D: Dim> ParticleSystem<D> {
    /// The previous step's multiplier as a fluid forcing (acceleration λ/ρf on the faces) for the
    /// *next* `NavierStokes::step`, written to `out` (`NavierStokes::face_forcing`, which the
    /// step empties but keeps allocated) as a sparse list per component of `(flat face index,
    /// acceleration)`: the cost is proportional to the faces the particles cover, not to the
    /// grid. Calling it tells the next [`Self::dlm_step`] that the fluid has received λⁿ·Δt, so it
    /// solves only for the increment (the incremental scheme of the module doc). Returns false
    /// (`out` left as it is, and the next step is the plain projection) when there is nothing to
    /// apply or [`Self::incremental`] is off.
    pub fn fluid_face_forcing(&mut self, out: &mut [Vec<(usize, f64)>; 3]) -> bool {
        self.lag_applied = false;
        if !self.incremental || self.last_fluid_density <= 0.0 || self.lagged.iter().all(|l| l.is_empty()) {
            return false;
        }
        let inv = 1.0 / self.last_fluid_density;
        let mut count = [0usize; 3];
        for f in self.lagged.iter().flatten() {
            count[f.axis] += if f.mirror != usize::MAX { 2 } else { 1 };
        }
        for (o, c) in out.iter_mut().zip(count) {
            o.clear();
            o.reserve(c);
        }
        for l in &self.lagged {
            for f in l {
                out[f.axis].push((f.idx, f.lambda * inv));
                if f.mirror != usize::MAX {
                    out[f.axis].push((f.mirror, f.lambda * inv));
                }
            }
        }
        self.lag_applied = true;
        true
    }

    /// Generalised force of the lagged multiplier the fluid already received,
    /// Q_prev = Σ h^D Jᵀλⁿ, per particle (zero when the fluid did not take it: `use_lag` off).
    pub(super) fn lagged_generalised_force(&self, dv: f64, use_lag: bool) -> Vec<Vec6> {
        self.lagged
            .par_iter()
            .map(|l| {
                // (Lists are empty for particles the lag does not apply to.)
                let mut q = Vec6::zeros();
                if use_lag {
                    for f in l {
                        let fw = FaceWeight { axis: f.axis, idx: f.idx, mirror: f.mirror, phi: 1.0, r: f.r };
                        q += jacobian_row::<D>(&fw) * (f.lambda * dv);
                    }
                }
                q
            })
            .collect()
    }

    /// The multiplier for the next step: λⁿ⁺¹_f = λⁿ_f (same particle, same face) + ρf φ (U − ũ)/Δt
    /// on the current footprints `fps` with the projection's `increments` φ (U − ũ); faces that
    /// left the footprint drop out. Each particle's old λ on a face of its new footprint is
    /// found by a merge of the two lists sorted by (axis, face) (already sorted unless it wraps
    /// a periodic axis; else a binary search), in parallel over particles. The lists of the
    /// step before last are reused as buffers (no fresh pages each step).
    pub(super) fn next_multiplier(&mut self, fps: &[Vec<FaceWeight>], increments: &[Vec<f64>], rho_f: f64, dt: f64, use_lag: bool) -> Vec<Vec<LagFace>> {
        let incremental = self.incremental;
        let mut spare = std::mem::take(&mut self.lag_spare);
        spare.resize_with(self.particles.len(), Vec::new);
        fps.par_iter()
            .zip(increments.par_iter())
            .zip(self.lagged.par_iter().zip(self.particles.par_iter()))
            .zip(spare.into_par_iter())
            .map(|(((fp, inc), (old, p)), mut out)| {
                out.clear();
                if !keeps_multiplier(incremental, p, rho_f) {
                    return out;
                }
                let old: &[LagFace] = if use_lag { old } else { &[] };
                let lag = |f: &FaceWeight, d: f64, lam_old: f64| LagFace { axis: f.axis, idx: f.idx, mirror: f.mirror, r: f.r, lambda: lam_old + rho_f * d / dt };
                if old.is_sorted_by_key(|f| (f.axis, f.idx)) && fp.is_sorted_by_key(|f| (f.axis, f.idx)) {
                    // Both lists sorted by (axis, face): one merge pass.
                    let mut k = 0;
                    out.extend(fp.iter().zip(inc).map(|(f, d)| {
                        let key = (f.axis, f.idx);
                        while k < old.len() && (old[k].axis, old[k].idx) < key {
                            k += 1;
                        }
                        let lam_old = if k < old.len() && (old[k].axis, old[k].idx) == key { old[k].lambda } else { 0.0 };
                        lag(f, *d, lam_old)
                    }));
                    return out;
                }
                let mut keys: Vec<((usize, usize), f64)> = old.iter().map(|f| ((f.axis, f.idx), f.lambda)).collect();
                if !keys.is_sorted_by_key(|k| k.0) {
                    keys.sort_unstable_by_key(|k| k.0);
                }
                out.extend(fp.iter().zip(inc).map(|(f, d)| {
                    let lam_old = keys.binary_search_by_key(&(f.axis, f.idx), |k| k.0).map_or(0.0, |i| keys[i].1);
                    lag(f, *d, lam_old)
                }));
                out
            })
            .collect()
    }
}

impl<D: Dim> ParticleSystem<D> {
    /// The marker surface's multiplier for the next step: on each particle's markers,
    /// λⁿ⁺¹_l = λⁿ_l + ρf μ_l/Δt (μ the last step's summed mismatch), then spread to the faces at
    /// the particle's *current* position (after the step moved it), as the face list the fluid
    /// forcing and Q_prev read. The multiplier moves with the particle. Light free particles keep
    /// it too: with the fluid inside taken from the grid, implicitly, a disk of ρs/ρf = 0.5 rises
    /// at a speed independent of the step (tests/particles_markers.rs). With `spread` off (the
    /// particles move again before the next step) the face lists are left empty, for
    /// [`ParticleSystem::respread_marker_lag`] to fill.
    pub(super) fn marker_multiplier(&mut self, grid: &MacGrid<D>, bcs: &crate::grid::Boundaries, rho_f: f64, dt: f64, use_lag: bool, spread: bool) -> Vec<Vec<LagFace>> {
        let incremental = self.incremental;
        let n = self.particles.len();
        let mut lag = std::mem::take(&mut self.marker_lag);
        lag.resize_with(n, Vec::new);
        let mu = std::mem::take(&mut self.marker_mu);
        let dv = grid.cell_volume();
        let sets = super::markers::marker_sets::<D>(self.particles.iter().map(|p| p.radius), grid.h, (self.retraction, self.marker_curvature));
        // (Without the spread here, the spares are left for the one after the contact sub-steps.)
        let (mut spare, mut lists) = if spread { (std::mem::take(&mut self.marker_spare), std::mem::take(&mut self.lag_spare)) } else { (Vec::new(), Vec::new()) };
        spare.resize_with(n, MarkerFootprint::default);
        lists.resize_with(n, Vec::new);
        #[allow(clippy::type_complexity)]
        let out: Vec<(Vec<f64>, (Vec<LagFace>, Option<([u64; 3], MarkerFootprint)>))> = self
            .particles
            .par_iter()
            .zip(lag.into_par_iter().zip(mu.into_par_iter().zip(sets.par_iter().zip(spare.into_par_iter().zip(lists.into_par_iter())))))
            .map(|(p, (mut lam, (mu, (set, (spare, list)))))| {
                if !incremental || mu.is_empty() {
                    return (Vec::new(), (Vec::new(), None));
                }
                if !use_lag || lam.len() != mu.len() {
                    lam = vec![0.0; mu.len()];
                }
                for (l, m) in lam.iter_mut().zip(&mu) {
                    *l += rho_f * m / dt;
                }
                if !spread {
                    return (lam, (Vec::new(), None));
                }
                let (lf, mfp) = spread_one(grid, bcs, p, set, (spare, list), &lam, dv);
                (lam, (lf, mfp))
            })
            .collect();
        let (lam, faces): (Vec<_>, Vec<_>) = out.into_iter().unzip();
        self.marker_lag = lam;
        let (faces, cache): (Vec<_>, Vec<_>) = faces.into_iter().unzip();
        self.marker_cache = cache;
        faces
    }

    /// The marker multiplier of every particle spread to the faces at its current position.
    pub(super) fn spread_marker_lag(&mut self, grid: &MacGrid<D>, bcs: &crate::grid::Boundaries) -> Vec<Vec<LagFace>> {
        let dv = grid.cell_volume();
        let sets = super::markers::marker_sets::<D>(self.particles.iter().map(|p| p.radius), grid.h, (self.retraction, self.marker_curvature));
        let empty = Vec::new();
        let n = self.particles.len();
        let mut spare = std::mem::take(&mut self.marker_spare);
        spare.resize_with(n, MarkerFootprint::default);
        // The lists of the step before are reused (those of this step's DLM step are replaced).
        let mut lists: Vec<Vec<LagFace>> = std::mem::take(&mut self.lag_spare);
        lists.resize_with(n, Vec::new);
        let (faces, cache): (Vec<_>, Vec<_>) = self
            .particles
            .par_iter()
            .zip(sets.par_iter().zip(spare.into_par_iter().zip(lists.into_par_iter())))
            .enumerate()
            .map(|(i, (p, (set, spare)))| {
                let lam = self.marker_lag.get(i).unwrap_or(&empty);
                if lam.is_empty() { (Vec::new(), None) } else { spread_one(grid, bcs, p, set, spare, lam, dv) }
            })
            .unzip();
        self.marker_cache = cache;
        faces
    }
}

/// One particle's marker multiplier `lam` spread to the faces at its current position, and the
/// marker footprint there (kept for the next step, [`ParticleSystem::marker_cache`]).
fn spread_one<D: Dim>(
    grid: &MacGrid<D>,
    bcs: &crate::grid::Boundaries,
    p: &Particle<D>,
    markers: &std::sync::Arc<[super::markers::Marker]>,
    (spare, mut lf): (MarkerFootprint, Vec<LagFace>),
    lam: &[f64],
    dv: f64,
) -> (Vec<LagFace>, Option<([u64; 3], MarkerFootprint)>) {
    let center = p.position_xyz();
    let mfp = super::markers::marker_footprint_reusing(grid, bcs, center, markers, spare);
    let faces = mfp.spread::<D>(lam, dv);
    lf.clear();
    lf.extend(mfp.faces.iter().zip(&faces).map(|(f, v)| LagFace { axis: f.axis, idx: f.idx, mirror: f.mirror, r: f.r, lambda: *v }));
    (lf, Some((center.map(f64::to_bits), mfp)))
}

/// Whether particle `p` keeps a multiplier for the next step. Light free particles (ρs < ρf)
/// keep the plain projection: with the lagged multiplier their explicit share of λⁿ feeds back
/// and grows (measured: a disk of ρs/ρf = 0.5 diverges), while the plain projection is stable
/// for every ρs > 0.
fn keeps_multiplier<D: Dim>(incremental: bool, p: &Particle<D>, rho_f: f64) -> bool {
    incremental && !(p.motion.is_free() && p.density < rho_f)
}
