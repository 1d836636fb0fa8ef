//! The footprints of one DLM step: drawn once per step at the particles' positions Gⁿ (or taken
//! from the cache that [`ParticleSystem::impose_rigid_velocity`] fills, when nothing moved in
//! between), cut below `min_fraction` (volume fraction) or turned into the interpolated surface,
//! and scaled where footprints of touching particles share a face so that Σ_p φ_p ≤ 1.

use super::footprint::{FaceWeight, Interp, ball_footprint, interpolated_faces};
use super::particle_system::{ParticleSystem, SurfaceTreatment};
use crate::grid::{Boundaries, MacGrid};
use dem_collisions::{Dim, Walls, minimum_image};
use rayon::prelude::*;

/// Everything a footprint depends on, bitwise: the ball, the samples, the grid and which faces
/// are periodic or Dirichlet.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct FootprintKey {
    center: [u64; 3],
    radius: u64,
    samples: usize,
    grid: ([usize; 3], u64, [u64; 3]),
    faces: [(bool, bool, bool); 3],
}

impl FootprintKey {
    pub(super) fn new<D: Dim>(grid: &MacGrid<D>, bcs: &Boundaries, center: [f64; 3], radius: f64, samples: usize) -> Self {
        let faces = std::array::from_fn(|a| (bcs.is_periodic(a), bcs.faces[a][0].is_dirichlet(), bcs.faces[a][1].is_dirichlet()));
        Self {
            center: center.map(f64::to_bits),
            radius: radius.to_bits(),
            samples,
            grid: (grid.n, grid.h.to_bits(), grid.origin.map(f64::to_bits)),
            faces,
        }
    }
}

/// A raw footprint (before the `min_fraction` cut) with the key it was drawn for.
pub(super) type CachedFootprint = Option<(FootprintKey, Vec<FaceWeight>)>;

impl<D: Dim> ParticleSystem<D> {
    /// The ball the raw footprint of a particle of radius `radius` is drawn on, and its samples:
    /// R − retraction·h with [`Self::samples`] for the volume fraction; R + h with one sample
    /// (only the listing matters) for the interpolated surface.
    pub(super) fn draw_ball(&self, radius: f64, h: f64) -> (f64, usize) {
        match self.boundary {
            SurfaceTreatment::VolumeFraction => (radius - self.retraction * h, self.samples),
            // (The ball's interior: the rigid velocity imposed on it, and taken again by the next
            // step's [`Self::observe_interior`]; the DLM step draws markers.)
            SurfaceTreatment::Markers => (radius, self.interior_samples()),
            SurfaceTreatment::Interpolated => (radius + h, 1),
        }
    }

    /// Each particle's raw footprint at its current position, and its key (for the cache).
    pub(super) fn draw_footprints(&self, grid: &MacGrid<D>, bcs: &Boundaries) -> Vec<CachedFootprint> {
        self.particles
            .par_iter()
            .map(|p| {
                let center = p.position_xyz();
                let (radius, samples) = self.draw_ball(p.radius, grid.h);
                Some((FootprintKey::new(grid, bcs, center, radius, samples), ball_footprint(grid, bcs, center, radius, samples)))
            })
            .collect()
    }

    /// The footprints at the current positions Gⁿ (parallel over particles; from the cache when
    /// its key matches bitwise), with the interpolation of each face for the interpolated
    /// surface (empty lists otherwise).
    pub(super) fn step_footprints(&mut self, grid: &MacGrid<D>, bcs: &Boundaries) -> (Vec<Vec<FaceWeight>>, Vec<Vec<Interp>>) {
        let mut cache = std::mem::take(&mut self.footprint_cache);
        cache.resize_with(self.particles.len(), || None);
        let min_fraction = self.min_fraction;
        let this = &*self;
        self.particles
            .par_iter()
            .zip(cache.into_par_iter())
            .map(|(p, cached)| {
                let center = p.position_xyz();
                let (radius, samples) = this.draw_ball(p.radius, grid.h);
                let mut fp = match cached {
                    Some((key, fp)) if key == FootprintKey::new(grid, bcs, center, radius, samples) => fp,
                    _ => ball_footprint(grid, bcs, center, radius, samples),
                };
                match this.boundary {
                    SurfaceTreatment::VolumeFraction => {
                        fp.retain(|f| f.phi >= min_fraction);
                        (fp, Vec::new())
                    }
                    SurfaceTreatment::Interpolated => interpolated_faces(grid, bcs, &fp, p.radius),
                    SurfaceTreatment::Markers => unreachable!("the marker surface draws its own footprints"),
                }
            })
            .unzip()
    }

    /// Scale the faces shared by several footprints so that Σ_p φ_p ≤ 1, which keeps u a convex
    /// combination of ũ and the rigid velocities; returns the largest Σ_p φ_p before the
    /// scaling. Only footprints of particles with a neighbour closer than R_i + R_j + 2h can
    /// share a face (a face with φ > 0 lies within R + h of its centre); the others have Σ φ = φ.
    pub(super) fn share_faces(&mut self, grid: &MacGrid<D>, bcs: &Boundaries, fps: &mut [Vec<FaceWeight>]) -> f64 {
        for a in 0..D::N {
            if self.fraction_sum[a].len() != grid.num_faces(a) {
                self.fraction_sum[a] = vec![0.0; grid.num_faces(a)];
            }
        }
        let crowded = self.crowded(grid, bcs);
        let mut max_sum: f64 = fps
            .par_iter()
            .zip(crowded.par_iter())
            .filter(|(_, c)| !**c)
            .map(|(fp, _)| fp.iter().fold(0.0f64, |m, f| m.max(f.phi)))
            .reduce(|| 0.0, f64::max);
        for (fp, _) in fps.iter().zip(&crowded).filter(|(_, c)| **c) {
            for f in fp {
                self.fraction_sum[f.axis][f.idx] += f.phi;
            }
        }
        let sums = &self.fraction_sum;
        max_sum = fps
            .par_iter_mut()
            .zip(crowded.par_iter())
            .filter(|(_, c)| **c)
            .map(|(fp, _)| {
                let mut m: f64 = 0.0;
                for f in fp.iter_mut() {
                    let s = sums[f.axis][f.idx];
                    m = m.max(s);
                    if s > 1.0 {
                        f.phi /= s;
                    }
                }
                m
            })
            .reduce(|| max_sum, f64::max);
        for (fp, _) in fps.iter().zip(&crowded).filter(|(_, c)| **c) {
            for f in fp {
                self.fraction_sum[f.axis][f.idx] = 0.0;
            }
        }
        max_sum
    }

    /// Which particles have a neighbour (minimum image on periodic axes) closer than
    /// R_i + R_j + 2h, by the contacts' cell list with cells at least 2 R_max + 2h wide; all of
    /// them when the box is less than three such cells along a periodic axis (where a footprint
    /// may meet its own periodic image).
    fn crowded(&mut self, grid: &MacGrid<D>, bcs: &Boundaries) -> Vec<bool> {
        let n = self.particles.len();
        let r_max = self.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        let side = 2.0 * r_max + 2.0 * grid.h;
        let (mut lo, mut hi) = (D::zero(), D::zero());
        for a in 0..D::N {
            if bcs.is_periodic(a) && ((grid.length(a) / side).floor() as i64).max(1) < 3 {
                return vec![true; n];
            }
            lo[a] = grid.origin[a];
            hi[a] = grid.origin[a] + grid.length(a);
        }
        let mut walls = Walls::<D>::closed(lo, hi);
        for a in (0..D::N).filter(|a| bcs.is_periodic(*a)) {
            walls = walls.with_periodic(a);
        }
        let positions: Vec<D::Vector> = self.particles.iter().map(|p| p.position).collect();
        self.cells.build(&positions, &walls, side);
        let cells = &self.cells;
        let particles = &self.particles;
        particles
            .par_iter()
            .enumerate()
            .map(|(i, p)| {
                let mut nb = [0usize; 27];
                let k = cells.neighbour_cells(cells.cell_of(i), &mut nb);
                nb[..k].iter().flat_map(|c| cells.cell(*c)).any(|&j| {
                    let j = j as usize;
                    if j == i {
                        return false;
                    }
                    let o = &particles[j];
                    let mut d2 = 0.0;
                    for a in 0..D::N {
                        let mut d = p.position[a] - o.position[a];
                        if bcs.is_periodic(a) {
                            d = minimum_image(d, grid.length(a));
                        }
                        d2 += d * d;
                    }
                    let lim = p.radius + o.radius + 2.0 * grid.h;
                    d2 < lim * lim
                })
            })
            .collect()
    }
}
