//! Direct solver of `(αI − βΔ_h) x = f` by real trigonometric transforms.
//!
//! `Δ_h = Σ_a I ⊗ Δ_a ⊗ I` is a sum of 1D operators, each diagonalised by one real transform
//! (`line.rs` lists the nine (location, lo, hi) cases and their eigenvalues `λ_a,k` of
//! `−h²Δ_a`). With forward maps `F_a` and their inverses,
//!
//! ```text
//! x = (⊗ F_a)^{-1} [ (⊗ F_a) f / (α + β/h² Σ_a λ_a,k_a) ].
//! ```
//!
//! **Singular case.** When `α = 0` and every active axis is Neumann/Neumann or periodic, the
//! all-constant mode (slot 0 on every axis) has denominator 0; its coefficient is set to 0,
//! i.e. the solver solves for `f − f̄` (`W`-weighted mean, see [`super::cg`]) and returns the
//! solution of zero `W`-weighted mean. Any other zero denominator yields
//! [`SolveError::NonFinite`].
//!
//! **Passes.** The block of unknowns is copied into a compact work array (x fastest) while the
//! contiguous axis is transformed; every further axis is transformed by tiles of
//! [`TILE`] neighbouring lines, gathered into a padded buffer (`stride = m + PAD`, to avoid 4K
//! aliasing), transformed and scattered back. One strided axis (the last, or in 3D the long
//! one) does forward transform, eigenvalue divide and inverse transform in one visit of the
//! tile. In 3D a short axis (`m ≤ line::DENSE_MAX`, e.g. 10 cells) is applied as a dense
//! matrix across whole rows inside the contiguous passes (a group of rows at fixed other
//! index is in cache). When the short axis is the contiguous one (the seed's 10 × 297 × 650
//! box), an x–y plane is in cache instead: the contiguous passes also transform its y lines,
//! and the z pass gathers tiles of [`TILE`] neighbouring (x, y) lines of whole planes. So a
//! 2D solve and a 3D solve with a short axis are three passes over the data, a 3D solve
//! without one five. All normalisations are folded into the divide.
//! Each line is processed independently, with per-thread scratch allocated once, so the
//! result does not depend on the thread count.
//!
//! With `verify`, the relative residual `‖A x − f̂‖₂/‖f‖₂` is computed with the operator of
//! [`super::cg::apply_operator`] and a fixed-order reduction.

mod line;
mod slab;

pub(crate) use line::AxisKind;
use line::{LinePlan, LineScratch, ScratchSize};
pub use slab::SlabTransformSolver;

use super::cg::{Grid, check_len, gather, sub_rows};
use super::{SolveError, SolveInfo, SolveLayout};
use rayon::prelude::*;
use std::sync::Mutex;

/// Lines per tile of a strided pass: 32 lines × 8 B = four cache lines per gathered row.
const TILE: usize = 32;
/// Tile line stride padding (elements), against cache-set aliasing for power-of-two lengths.
const PAD: usize = 8;
/// Row segment width of the dense strided passes (2 KB per row, 16 rows fit in L1/L2).
const DENSE_TILE: usize = 256;
/// Verify threshold of [`TransformSolver::solve`].
pub const VERIFY_TOL: f64 = 1e-10;

/// Per-thread scratch.
struct Scratch {
    line: LineScratch,
    tile: Vec<f64>,
}

/// What the fused axis does with a line between forward and inverse transform.
#[derive(Copy, Clone)]
struct Divide<'a> {
    /// Eigenvalues of axis 0, per x index.
    lam_x: &'a [f64],
    /// Eigenvalues of the other non-fused axis (`[0]` in 2D), per its index `o`.
    lam_o: &'a [f64],
    /// Eigenvalues of the fused axis.
    lam: &'a [f64],
    alpha: f64,
    /// `β/h²`.
    bc: f64,
    /// `Π scale_a`.
    scale: f64,
    /// Zero the all-constant mode.
    singular: bool,
}

impl Divide<'_> {
    /// Multiply the coefficients `line[k]` of the line at x mode `i0`, other mode `o`.
    #[inline]
    fn apply(&self, i0: usize, o: usize, line: &mut [f64]) {
        let c = self.alpha + self.bc * (self.lam_x[i0] + self.lam_o[o]);
        let (s, bc) = (self.scale, self.bc);
        for (v, l) in line.iter_mut().zip(self.lam) {
            *v *= s / (c + bc * l);
        }
        if self.singular && i0 == 0 && o == 0 {
            line[0] = 0.0;
        }
    }

    #[inline]
    fn factor(&self, i0: usize, o: usize, k: usize) -> f64 {
        if self.singular && i0 == 0 && o == 0 && k == 0 {
            0.0
        } else {
            self.scale / (self.alpha + self.bc * (self.lam_x[i0] + self.lam_o[o] + self.lam[k]))
        }
    }
}

#[derive(Copy, Clone)]
enum Mode<'a> {
    Forward,
    Inverse,
    Fused(Divide<'a>),
}

/// The checks every transform solve makes before it starts (the data's length, finite
/// coefficients, not both zero) and, with `rhs`, the right-hand side kept for the residual
/// (`rhs` resized to `n`).
pub(super) fn check_solve(layout: &SolveLayout, data: &[f64], alpha: f64, beta: f64, rhs: Option<&mut Vec<f64>>, n: usize) -> Result<(), SolveError> {
    check_len(layout, data.len(), "data")?;
    if !(alpha.is_finite() && beta.is_finite()) || (alpha == 0.0 && beta == 0.0) {
        return Err(SolveError::Coefficients { method: "the transform solver", needs: "finite alpha, beta, not both 0", alpha, beta });
    }
    if let Some(rhs) = rhs {
        rhs.resize(n, 0.0);
        gather(layout, data, rhs);
    }
    Ok(())
}

/// The outcome of a verified direct solve: the solution `data` gathered into `work`, its relative
/// residual against the kept right-hand side `rhs`, refused when not finite or above
/// [`VERIFY_TOL`].
pub(super) fn verified(grid: &Grid, layout: &SolveLayout, data: &[f64], work: &mut [f64], rhs: &[f64], (alpha, beta): (f64, f64)) -> Result<SolveInfo, SolveError> {
    gather(layout, data, work);
    let res = grid.relative_residual(work, rhs, alpha, beta);
    if !res.is_finite() {
        return Err(SolveError::NonFinite);
    }
    if res > VERIFY_TOL {
        return Err(SolveError::Tolerance { residual: res, tol: VERIFY_TOL, iterations: 1 });
    }
    Ok(SolveInfo { iterations: 1, residual: Some(res) })
}

/// Direct solver of `(αI − βΔ_h)x = f` for one layout; plans and scratch are made once.
pub struct TransformSolver {
    layout: SolveLayout,
    grid: Grid,
    plans: Vec<LinePlan>,
    /// Axis whose forward transform, divide and inverse run in one pass.
    fused: usize,
    /// A short (dense) strided axis applied inside the contiguous passes, if any.
    merged: Option<usize>,
    /// 3D with a short (dense) contiguous axis: the y transforms run inside the contiguous
    /// passes, plane by plane, and the fused z pass tiles whole x–y planes.
    plane: bool,
    /// `Π scale_a`.
    scale: f64,
    /// Compact work array (the block of unknowns, x fastest).
    work: Vec<f64>,
    /// Copy of `f` for verify (allocated on first use).
    rhs: Vec<f64>,
    scratch_size: ScratchSize,
    tile_len: usize,
    /// One scratch per rayon worker index.
    pool: Vec<Mutex<Scratch>>,
}

impl TransformSolver {
    /// Plan the transforms for `layout` (validated as in the module docs of [`super::cg`]).
    pub fn new(layout: SolveLayout) -> Result<Self, SolveError> {
        Self::build(layout, false)
    }

    /// Like [`Self::new`] but with dense matrices on every axis: O(m²) per line, a reference
    /// for tests on small grids.
    pub fn new_dense(layout: SolveLayout) -> Result<Self, SolveError> {
        Self::build(layout, true)
    }

    fn build(layout: SolveLayout, dense: bool) -> Result<Self, SolveError> {
        let grid = Grid::new(&layout)?;
        let nd = layout.ndim;
        let mut planner = realfft::RealFftPlanner::new();
        let mut dct = rustdct::DctPlanner::new();
        let plans: Vec<LinePlan> = (0..nd)
            .map(|a| LinePlan::new(AxisKind::of(&layout.axes[a]), grid.m[a], dense, &mut planner, &mut dct))
            .collect();
        let is_dense = |a: usize| plans[a].dense_matrices().is_some();
        // 3D with one short axis: apply it inside the contiguous passes (rows of one group are
        // in cache together) and fuse the other, so a 3D solve is three passes as in 2D.
        let (fused, merged) = match nd {
            3 if is_dense(1) => (2, Some(1)),
            3 if is_dense(2) => (1, Some(2)),
            _ => (nd - 1, None),
        };
        // 3D with a short contiguous axis (e.g. 10 × 297 × 650): an x–y plane is small enough
        // to stay in cache, so its y lines are transformed in the contiguous passes, and the
        // z pass gathers tiles of neighbouring (x, y) lines: three passes as in 2D.
        let plane = nd == 3 && merged.is_none() && is_dense(0);
        let scale = plans.iter().map(|p| p.scale).product();
        let scratch_size = plans.iter().fold(ScratchSize::default(), |s, p| s.max(p.scratch_size()));
        let tile_len = (1..nd)
            .map(|a| if is_dense(a) { grid.m[a] * DENSE_TILE.max(grid.m[0]) } else { TILE * (grid.m[a] + PAD) })
            .max()
            .unwrap_or(0)
            .max(if plane {
                2 * grid.m[0] * (grid.m[1] + PAD)
            } else {
                0
            });
        let work = vec![0.0; grid.len()];
        Ok(Self {
            layout,
            grid,
            plans,
            fused,
            merged,
            plane,
            scale,
            work,
            rhs: Vec::new(),
            scratch_size,
            tile_len,
            pool: Vec::new(),
        })
    }

    /// The layout this solver was planned for.
    pub fn layout(&self) -> &SolveLayout {
        &self.layout
    }

    /// Solve in place: `data` (extents `layout.dims`) holds `f` on `layout.sub` on entry and
    /// `x` on exit; entries outside `layout.sub` are neither read nor written. With `verify`,
    /// the relative residual `‖A x − f̂‖₂/‖f‖₂` is computed (fixed-order reduction) and returned,
    /// and [`SolveError::Tolerance`] is returned if it exceeds [`VERIFY_TOL`]. `α = β = 0` or
    /// non-finite coefficients give [`SolveError::Coefficients`]; a non-finite result gives
    /// [`SolveError::NonFinite`]. See the module docs for the singular case.
    pub fn solve(&mut self, data: &mut [f64], alpha: f64, beta: f64, verify: bool) -> Result<SolveInfo, SolveError> {
        check_solve(&self.layout, data, alpha, beta, verify.then_some(&mut self.rhs), self.grid.len())?;
        let threads = rayon::current_num_threads();
        while self.pool.len() < threads {
            self.pool.push(Mutex::new(self.new_scratch()));
        }
        let nd = self.layout.ndim;
        let fused = self.fused;
        // The strided axis that is neither fused nor merged (3D without a short axis).
        let middle = (nd == 3 && self.merged.is_none() && !self.plane).then_some(1);
        let other = if nd == 3 { 3 - fused } else { 0 };
        let zero = [0.0];
        let divide = Divide {
            lam_x: &self.plans[0].lambda,
            lam_o: if nd == 3 { &self.plans[other].lambda } else { &zero },
            lam: &self.plans[fused].lambda,
            alpha,
            bc: beta * self.grid.inv_h2,
            scale: self.scale,
            singular: self.grid.singular(alpha),
        };
        let ctx = Ctx {
            m: self.grid.m,
            plans: &self.plans,
            pool: &self.pool,
            scratch_size: self.scratch_size,
            tile_len: self.tile_len,
            merged: self.merged,
            plane: self.plane,
        };
        ctx.forward_contiguous(&self.layout, data, &mut self.work);
        if let Some(a) = middle {
            ctx.strided(&mut self.work, a, Mode::Forward);
        }
        ctx.strided(&mut self.work, fused, Mode::Fused(divide));
        if let Some(a) = middle {
            ctx.strided(&mut self.work, a, Mode::Inverse);
        }
        let finite = ctx.inverse_contiguous(&self.layout, &mut self.work, data);
        if !finite {
            return Err(SolveError::NonFinite);
        }
        if !verify {
            return Ok(SolveInfo { iterations: 1, residual: None });
        }
        verified(&self.grid, &self.layout, data, &mut self.work, &self.rhs, (alpha, beta))
    }

    fn new_scratch(&self) -> Scratch {
        Scratch { line: self.scratch_size.alloc(), tile: vec![0.0; self.tile_len] }
    }
}

/// Borrowed plan data shared by the passes.
struct Ctx<'a> {
    m: [usize; 3],
    plans: &'a [LinePlan],
    pool: &'a [Mutex<Scratch>],
    scratch_size: ScratchSize,
    tile_len: usize,
    merged: Option<usize>,
    plane: bool,
}

impl Ctx<'_> {
    /// Run `f` with this worker's scratch (a fresh one if the worker has none or it is busy,
    /// which the pool sizing should prevent).
    fn with_scratch<R>(&self, f: impl FnOnce(&mut Scratch) -> R) -> R {
        if let Some(slot) = rayon::current_thread_index().and_then(|i| self.pool.get(i))
            && let Ok(mut s) = slot.try_lock()
        {
            return f(&mut s);
        }
        let mut s = Scratch { line: self.scratch_size.alloc(), tile: vec![0.0; self.tile_len] };
        f(&mut s)
    }

    /// Lines per parallel job of the contiguous passes (about 64 K values per job).
    fn row_batch(&self) -> usize {
        (65_536 / self.m[0]).max(1)
    }

    /// Copy `data` on `sub` into `work` and transform along axis 0 (and the merged axis).
    fn forward_contiguous(&self, layout: &SolveLayout, data: &[f64], work: &mut [f64]) {
        let m0 = self.m[0];
        let m1 = self.m[1];
        let [d0, d1, _] = layout.dims;
        let plan = &self.plans[0];
        let offset = |r: usize| {
            let (i1, i2) = (r % m1, r / m1);
            layout.sub[0].start + d0 * (layout.sub[1].start + i1 + d1 * (layout.sub[2].start + i2))
        };
        if let Some(b) = self.merged {
            let fwd = self.plans[b].dense_matrices().map(|(f, _)| f).unwrap_or_default();
            let mut groups = self.row_groups(work, b);
            groups.par_iter_mut().enumerate().for_each(|(key, rows)| {
                self.with_scratch(|s| {
                    for (j, row) in rows.iter_mut().enumerate() {
                        let r = if b == 2 { key + m1 * j } else { j + m1 * key };
                        plan.forward_from(&data[offset(r)..offset(r) + m0], row, &mut s.line);
                    }
                    dense_rows_in_place(fwd, rows, &mut s.tile);
                })
            });
            return;
        }
        if self.plane {
            let py = &self.plans[1];
            let fwd = plan.dense_matrices().map(|(f, _)| f).unwrap_or_default();
            let stride = m1 + PAD;
            work.par_chunks_mut(m0 * m1)
                .enumerate()
                .for_each(|(i2, plane)| {
                    self.with_scratch(|s| {
                        // Gather the plane transposed (tile line x = the y line at x), apply the
                        // dense x matrix across whole y lines, transform each y line, scatter.
                        let (a, b) = s.tile.split_at_mut(m0 * stride);
                        let b = &mut b[..m0 * stride];
                        for i1 in 0..m1 {
                            let off = offset(i1 + m1 * i2);
                            for (x, v) in data[off..off + m0].iter().enumerate() {
                                a[x * stride + i1] = *v;
                            }
                        }
                        dense_lines(fwd, a, b, m0, stride, m1);
                        for line in b.chunks_exact_mut(stride) {
                            py.forward(&mut line[..m1], &mut s.line);
                        }
                        for (i1, row) in plane.chunks_exact_mut(m0).enumerate() {
                            for (x, v) in row.iter_mut().enumerate() {
                                *v = b[x * stride + i1];
                            }
                        }
                    })
                });
            return;
        }
        let batch = self.row_batch();
        work.par_chunks_mut(m0 * batch).enumerate().for_each(|(b, rows)| {
            self.with_scratch(|s| {
                for (i, row) in rows.chunks_mut(m0).enumerate() {
                    let off = offset(b * batch + i);
                    plan.forward_from(&data[off..off + m0], row, &mut s.line);
                }
            })
        });
    }

    /// Rows of the compact array grouped by the coordinate other than the merged axis `b`,
    /// each group ordered along `b`.
    fn row_groups<'w>(&self, work: &'w mut [f64], b: usize) -> Vec<Vec<&'w mut [f64]>> {
        let [m0, m1, m2] = self.m;
        group_rows(work.chunks_mut(m0), m1, m2, b)
    }

    /// Inverse transform along the merged axis and axis 0, writing `data` on `sub`; false if
    /// a value is not finite.
    fn inverse_contiguous(&self, layout: &SolveLayout, work: &mut [f64], data: &mut [f64]) -> bool {
        let m0 = self.m[0];
        let plan = &self.plans[0];
        let rows = sub_rows(layout, data);
        if let Some(b) = self.merged {
            let inv = self.plans[b].dense_matrices().map(|(_, g)| g).unwrap_or_default();
            let [_, m1, m2] = self.m;
            let mut dgroups = group_rows(rows.into_iter(), m1, m2, b);
            let mut wgroups = self.row_groups(work, b);
            return wgroups
                .par_iter_mut()
                .zip(dgroups.par_iter_mut())
                .map(|(wrows, drows)| {
                    self.with_scratch(|s| {
                        dense_rows_in_place(inv, wrows, &mut s.tile);
                        let mut ok = true;
                        for (w, d) in wrows.iter_mut().zip(drows.iter_mut()) {
                            plan.inverse_to(w, d, &mut s.line);
                            ok &= d.iter().fold(true, |ok, v| ok & v.is_finite());
                        }
                        ok
                    })
                })
                .reduce(|| true, |a, b| a && b);
        }
        let mut rows = rows;
        if self.plane {
            let (m1, py) = (self.m[1], &self.plans[1]);
            let inv = plan.dense_matrices().map(|(_, g)| g).unwrap_or_default();
            let stride = m1 + PAD;
            return rows
                .par_chunks_mut(m1)
                .zip(work.par_chunks_mut(m0 * m1))
                .map(|(dst, plane)| {
                    self.with_scratch(|s| {
                        // The forward plane steps in reverse order.
                        let (a, b) = s.tile.split_at_mut(m0 * stride);
                        let b = &mut b[..m0 * stride];
                        for (i1, row) in plane.chunks_exact(m0).enumerate() {
                            for (x, v) in row.iter().enumerate() {
                                b[x * stride + i1] = *v;
                            }
                        }
                        for line in b.chunks_exact_mut(stride) {
                            py.inverse(&mut line[..m1], &mut s.line);
                        }
                        dense_lines(inv, b, a, m0, stride, m1);
                        let mut ok = true;
                        for (i1, d) in dst.iter_mut().enumerate() {
                            for (x, v) in d.iter_mut().enumerate() {
                                *v = a[x * stride + i1];
                                ok &= v.is_finite();
                            }
                        }
                        ok
                    })
                })
                .reduce(|| true, |a, b| a && b);
        }
        let batch = self.row_batch();
        rows.par_chunks_mut(batch)
            .zip(work.par_chunks_mut(m0 * batch))
            .map(|(dst, src)| {
                self.with_scratch(|s| {
                    let mut ok = true;
                    for (d, w) in dst.iter_mut().zip(src.chunks_mut(m0)) {
                        plan.inverse_to(w, d, &mut s.line);
                        ok &= d.iter().fold(true, |ok, v| ok & v.is_finite());
                    }
                    ok
                })
            })
            .reduce(|| true, |a, b| a && b)
    }

    /// Transform along the strided axis `a` (1 or 2) of the compact array.
    fn strided(&self, work: &mut [f64], a: usize, mode: Mode<'_>) {
        let [m0, m1, m2] = self.m;
        let plan = &self.plans[a];
        let ma = self.m[a];
        let dense = plan.dense_matrices();
        if self.plane && a == 2 {
            // Whole x–y planes as rows; line c of a plane is (x, y) = (c mod m0, c / m0).
            let w = m0 * m1;
            let nt = w.div_ceil(TILE);
            let mut tiles: Vec<Vec<&mut [f64]>> = (0..nt).map(|_| Vec::with_capacity(ma)).collect();
            for plane in work.chunks_mut(w) {
                for (t, seg) in plane.chunks_mut(TILE).enumerate() {
                    tiles[t].push(seg);
                }
            }
            tiles.par_iter_mut().enumerate().for_each(|(t, segs)| {
                self.with_scratch(|s| {
                    fft_tile(
                        segs,
                        plan,
                        mode,
                        t * TILE,
                        0,
                        Some(m0),
                        &mut s.tile,
                        &mut s.line,
                    )
                })
            });
            return;
        }
        let tw = if dense.is_some() {
            DENSE_TILE.min(m0)
        } else {
            TILE
        };
        let nt = m0.div_ceil(tw);
        // Tile key: the coordinate of the other strided axis, then the x segment.
        let other = if a == 1 { m2 } else { m1 };
        let mut tiles: Vec<Vec<&mut [f64]>> = (0..other * nt).map(|_| Vec::with_capacity(ma)).collect();
        for (r, row) in work.chunks_mut(m0).enumerate() {
            let (i1, i2) = (r % m1, r / m1);
            let o = if a == 1 { i2 } else { i1 };
            for (t, seg) in row.chunks_mut(tw).enumerate() {
                tiles[o * nt + t].push(seg);
            }
        }
        tiles.par_iter_mut().enumerate().for_each(|(key, segs)| {
            let (o, t) = (key / nt, key % nt);
            let x0 = t * tw;
            self.with_scratch(|s| match dense {
                Some((fwd, inv)) => dense_tile(segs, ma, fwd, inv, mode, x0, o, &mut s.tile),
                None => fft_tile(segs, plan, mode, x0, o, None, &mut s.tile, &mut s.line),
            })
        });
    }
}

/// Gather a tile of lines (`segs[j][t]` = element j of line t), transform each line, scatter.
/// Line `t` is at x mode `x0 + t` and other mode `o`, or with `split = Some(m0)` at the
/// combined plane index `c = x0 + t` = (x mode `c mod m0`, other mode `c / m0`).
// A leaf kernel over one tile (segments, plan, modes, scratch); its arguments are its operands.
#[allow(clippy::too_many_arguments)]
fn fft_tile(
    segs: &mut [&mut [f64]],
    plan: &LinePlan,
    mode: Mode<'_>,
    x0: usize,
    o: usize,
    split: Option<usize>,
    tile: &mut [f64],
    ls: &mut LineScratch,
) {
    let ma = segs.len();
    let w = segs[0].len();
    let stride = ma + PAD;
    let tile = &mut tile[..w * stride];
    // Blocks of 8 segments: each tile line receives one full cache line per block.
    let mut j0 = 0;
    while j0 < ma {
        let nb = (ma - j0).min(8);
        let block = &segs[j0..j0 + nb];
        for (t, line) in tile.chunks_exact_mut(stride).enumerate() {
            for (d, seg) in line[j0..j0 + nb].iter_mut().zip(block) {
                *d = seg[t];
            }
        }
        j0 += nb;
    }
    for (t, line) in tile.chunks_exact_mut(stride).enumerate() {
        let line = &mut line[..ma];
        match mode {
            Mode::Forward => plan.forward(line, ls),
            Mode::Inverse => plan.inverse(line, ls),
            Mode::Fused(d) => {
                plan.forward(line, ls);
                let (i0, io) = match split {
                    Some(m0) => ((x0 + t) % m0, (x0 + t) / m0),
                    None => (x0 + t, o),
                };
                d.apply(i0, io, line);
                plan.inverse(line, ls);
            }
        }
    }
    let mut j0 = 0;
    while j0 < ma {
        let nb = (ma - j0).min(8);
        let block = &mut segs[j0..j0 + nb];
        for (t, line) in tile.chunks_exact(stride).enumerate() {
            for (s, seg) in line[j0..j0 + nb].iter().zip(block.iter_mut()) {
                seg[t] = *s;
            }
        }
        j0 += nb;
    }
}

/// Dense transform of a block of `ma` row segments along the strided axis: `out_k = Σ_j M_kj
/// seg_j`, vectorised over the segment.
// A leaf kernel over one tile, as `fft_tile`.
#[allow(clippy::too_many_arguments)]
fn dense_tile(segs: &mut [&mut [f64]], ma: usize, fwd: &[f64], inv: &[f64], mode: Mode<'_>, x0: usize, o: usize, tmp: &mut [f64]) {
    let w = segs[0].len();
    let tmp = &mut tmp[..ma * w];
    match mode {
        Mode::Forward => {
            dense_rows(fwd, segs, w, tmp);
        }
        Mode::Inverse => {
            dense_rows(inv, segs, w, tmp);
        }
        Mode::Fused(d) => {
            dense_rows(fwd, segs, w, tmp);
            for k in 0..ma {
                for (t, v) in tmp[k * w..(k + 1) * w].iter_mut().enumerate() {
                    *v *= d.factor(x0 + t, o, k);
                }
            }
            // Second product back into the segments.
            for (j, seg) in segs.iter_mut().enumerate() {
                seg.fill(0.0);
                for k in 0..ma {
                    let c = inv[j * ma + k];
                    for (o, v) in seg.iter_mut().zip(&tmp[k * w..(k + 1) * w]) {
                        *o += c * v;
                    }
                }
            }
            return;
        }
    }
    for (k, seg) in segs.iter_mut().enumerate() {
        seg.copy_from_slice(&tmp[k * w..(k + 1) * w]);
    }
}

/// `dst line k = Σ_j mat[k][j] · src line j` (summed in the order j = 0, 1, …) for `m`
/// lines of length `len` at `stride` in `src` and `dst`.
fn dense_lines(mat: &[f64], src: &[f64], dst: &mut [f64], m: usize, stride: usize, len: usize) {
    for k in 0..m {
        let out = &mut dst[k * stride..k * stride + len];
        out.fill(0.0);
        for j in 0..m {
            let c = mat[k * m + j];
            for (o, v) in out.iter_mut().zip(&src[j * stride..j * stride + len]) {
                *o += c * v;
            }
        }
    }
}

/// `tmp[k] = Σ_j mat[k][j] · segs[j]` for row segments of width `w`.
fn dense_rows(mat: &[f64], segs: &[&mut [f64]], w: usize, tmp: &mut [f64]) {
    let ma = segs.len();
    for k in 0..ma {
        let out = &mut tmp[k * w..(k + 1) * w];
        out.fill(0.0);
        for (j, seg) in segs.iter().enumerate() {
            let c = mat[k * ma + j];
            for (o, v) in out.iter_mut().zip(seg.iter()) {
                *o += c * v;
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::solver::cg::{CgParams, apply_operator, cg_solve, gather};
    use crate::solver::{AxisBc, AxisSpec, Location};
    use faer::prelude::*;

    /// The nine distinct axis operators (periodic once per location).
    pub(crate) fn specs() -> Vec<AxisSpec> {
        use AxisBc::*;
        let mut v = Vec::new();
        for location in [Location::Center, Location::Node] {
            for (lo, hi) in [(Dirichlet, Dirichlet), (Neumann, Neumann), (Neumann, Dirichlet), (Dirichlet, Neumann)] {
                v.push(AxisSpec { location, lo, hi });
            }
        }
        v.push(AxisSpec { location: Location::Center, lo: Periodic, hi: Periodic });
        v
    }

    /// Periodic with Node unknowns: the same operator as Center periodic.
    pub(crate) fn node_periodic() -> AxisSpec {
        AxisSpec { location: Location::Node, lo: AxisBc::Periodic, hi: AxisBc::Periodic }
    }

    /// SplitMix64 → uniform in [−1, 1).
    pub(crate) struct Rng(pub u64);
    impl Rng {
        pub(crate) fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// Layout with the block `m` inside margins of 2 (low) and 1 (high) on active axes.
    pub(crate) fn layout(m: [usize; 3], ndim: usize, axes: [AxisSpec; 3], h: f64) -> SolveLayout {
        let dims = std::array::from_fn(|a| if a < ndim { m[a] + 3 } else { 1 });
        let sub = std::array::from_fn(|a| if a < ndim { 2..2 + m[a] } else { 0..1 });
        SolveLayout { dims, sub, ndim, h, axes }
    }

    /// Random values on the whole array (margins included, to catch reads and writes there).
    pub(crate) fn random_data(l: &SolveLayout, seed: u64) -> Vec<f64> {
        let mut rng = Rng(seed);
        (0..l.dims.iter().product::<usize>()).map(|_| rng.next()).collect()
    }

    pub(crate) fn compact(l: &SolveLayout, data: &[f64]) -> Vec<f64> {
        let n = l.sub.iter().map(|r| r.len()).product();
        let mut c = vec![0.0; n];
        gather(l, data, &mut c);
        c
    }

    /// Full-array index of compact index `i`.
    fn full_index(l: &SolveLayout, i: usize) -> usize {
        let m0 = l.sub[0].len();
        let m1 = l.sub[1].len();
        let (i0, i1, i2) = (i % m0, (i / m0) % m1, i / (m0 * m1));
        (l.sub[0].start + i0) + l.dims[0] * ((l.sub[1].start + i1) + l.dims[1] * (l.sub[2].start + i2))
    }

    /// Reference solution: dense matrix of `apply_operator`, faer partial-pivot LU. In the
    /// singular case the bordered system `[A 1; wᵀ 0][x; μ] = [f; 0]` gives the solution of
    /// `A x = f − f̄` with zero `W`-mean.
    pub(crate) fn dense_solve(l: &SolveLayout, f_full: &[f64], alpha: f64, beta: f64) -> Vec<f64> {
        let g = Grid::new(l).unwrap();
        let n = g.len();
        let singular = g.singular(alpha);
        let nn = if singular { n + 1 } else { n };
        let full_len = f_full.len();
        let mut a = Mat::<f64>::zeros(nn, nn);
        let mut e = vec![0.0; full_len];
        let mut out = vec![0.0; full_len];
        for j in 0..n {
            e.iter_mut().for_each(|v| *v = 0.0);
            e[full_index(l, j)] = 1.0;
            apply_operator(l, &e, alpha, beta, &mut out).unwrap();
            let col = compact(l, &out);
            for i in 0..n {
                a[(i, j)] = col[i];
            }
        }
        let f = compact(l, f_full);
        let mut b = Mat::<f64>::zeros(nn, 1);
        for i in 0..n {
            b[(i, 0)] = f[i];
        }
        if singular {
            let (m0, m1) = (g.m[0], g.m[1]);
            for i in 0..n {
                a[(i, n)] = 1.0;
                a[(n, i)] = g.ax[0].weight[i % m0] * g.ax[1].weight[(i / m0) % m1] * g.ax[2].weight[i / (m0 * m1)];
            }
        }
        let x = a.partial_piv_lu().solve(&b);
        (0..n).map(|i| x[(i, 0)]).collect()
    }

    pub(crate) fn rel_err(a: &[f64], b: &[f64]) -> f64 {
        let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
        let n: f64 = b.iter().map(|y| y * y).sum();
        (d / n).sqrt()
    }

    /// Transform (with verify) against the dense LU on one layout; also checks that entries
    /// outside `sub` are untouched and the verify residual is below 1e-12.
    fn check_against_dense(l: &SolveLayout, alpha: f64, beta: f64, seed: u64) {
        let f = random_data(l, seed);
        let mut x = f.clone();
        let mut s = TransformSolver::new(l.clone()).unwrap();
        let info = s.solve(&mut x, alpha, beta, true).unwrap_or_else(|e| panic!("{l:?} alpha {alpha}: {e}"));
        let res = info.residual.unwrap();
        assert!(res < 1e-12, "residual {res:e} for {:?} alpha {alpha}", l.axes);
        let xr = dense_solve(l, &f, alpha, beta);
        let err = rel_err(&compact(l, &x), &xr);
        assert!(err < 1e-10, "error {err:e} vs dense LU for {:?} m {:?} alpha {alpha}", l.axes, l.sub);
        for i in 0..f.len() {
            let inside = (0..3).all(|a| {
                let c = [i % l.dims[0], (i / l.dims[0]) % l.dims[1], i / (l.dims[0] * l.dims[1])][a];
                l.sub[a].contains(&c)
            });
            if !inside {
                assert_eq!(x[i].to_bits(), f[i].to_bits(), "entry {i} outside sub was written");
            }
        }
    }

    /// Law: for all 9×9 (location, lo, hi)/periodic pairs in 2D, Poisson (α = 0) and Helmholtz
    /// (α = 30, β = 1, h = 0.1), on a 35×18 block (fast transforms, odd x and even y lengths, two x tiles) and a 6×17 block
    /// (dense contiguous axis) inside margins, the transform solution equals the dense-LU
    /// solution of the `apply_operator` matrix to 1e-10 relative (2-norm), the verify residual
    /// is < 1e-12, and entries outside `sub` are bitwise untouched. Singular cases compare the
    /// zero-`W`-mean solutions.
    #[test]
    fn transform_matches_dense_lu_2d() {
        let specs = specs();
        let mut seed = 1;
        for m in [[35, 18, 1], [6, 17, 1]] {
            for &sx in &specs {
                for &sy in &specs {
                    for alpha in [0.0, 30.0] {
                        seed += 1;
                        let l = layout(m, 2, [sx, sy, specs[0]], 0.1);
                        check_against_dense(&l, alpha, 1.0, seed);
                    }
                }
            }
        }
        // Node-located periodic axis: same operator, same solver path.
        let l = layout([20, 18, 1], 2, [node_periodic(), node_periodic(), specs[0]], 0.1);
        check_against_dense(&l, 0.0, 1.0, 99);
    }

    /// Law: in 3D, every axis operator on every axis (the other two axes cycling through the
    /// list), Poisson and Helmholtz, on an 18×3×17 block (dense middle axis, fast fused z) and a
    /// 17×18×3 block (fast strided y, dense fused z) and a 19×3×4 block (both short axes
    /// dense): transform = dense LU to 1e-10 relative,
    /// verify residual < 1e-12, margins untouched.
    #[test]
    fn transform_matches_dense_lu_3d() {
        let specs = specs();
        let mut seed = 1000;
        for m in [[18, 3, 17], [17, 18, 3], [19, 3, 4]] {
            for (k, &s) in specs.iter().enumerate() {
                for a in 0..3 {
                    let mut axes = [specs[(k + 1) % 9], specs[(k + 4) % 9], specs[(k + 7) % 9]];
                    axes[a] = s;
                    for alpha in [0.0, 30.0] {
                        seed += 1;
                        let l = layout(m, 3, axes, 0.1);
                        check_against_dense(&l, alpha, 1.0, seed);
                    }
                }
            }
        }
        // The singular all-Neumann/periodic 3D cases.
        let nn = [specs[1], specs[5], specs[8]];
        check_against_dense(&layout([17, 17, 3], 3, nn, 0.1), 0.0, 1.0, 7);
        check_against_dense(&layout([17, 3, 17], 3, [specs[5], specs[8], specs[1]], 0.1), 0.0, 1.0, 8);
    }

    /// Law: [`TransformSolver::new_dense`] (dense matrices on every axis) and the fast plan give
    /// the same solution to 1e-10 relative for all 9×9 axis pairs on a 26×21 block, α = 0 and
    /// α = 30.
    #[test]
    fn dense_plan_matches_fast_plan() {
        let specs = specs();
        let mut seed = 9000;
        for &sx in &specs {
            for &sy in &specs {
                for alpha in [0.0, 30.0] {
                    seed += 1;
                    let l = layout([26, 21, 1], 2, [sx, sy, specs[0]], 0.1);
                    let f = random_data(&l, seed);
                    let (mut x, mut y) = (f.clone(), f.clone());
                    TransformSolver::new(l.clone()).unwrap().solve(&mut x, alpha, 1.0, false).unwrap();
                    TransformSolver::new_dense(l.clone()).unwrap().solve(&mut y, alpha, 1.0, true).unwrap();
                    let err = rel_err(&compact(&l, &x), &compact(&l, &y));
                    assert!(err < 1e-10, "fast vs dense plan {err:e} for {sx:?} {sy:?} alpha {alpha}");
                }
            }
        }
    }

    fn check_against_cg(l: &SolveLayout, alpha: f64, beta: f64, seed: u64) {
        let f = random_data(l, seed);
        let mut x = f.clone();
        TransformSolver::new(l.clone()).unwrap().solve(&mut x, alpha, beta, false).unwrap();
        let mut y = f.clone();
        let info = cg_solve(l, &mut y, alpha, beta, CgParams { tol: 1e-13, max_iterations: 20_000 })
            .unwrap_or_else(|e| panic!("CG {:?} alpha {alpha}: {e}", l.axes));
        let err = rel_err(&compact(l, &x), &compact(l, &y));
        assert!(err < 1e-8, "transform vs CG {err:e} for {:?} alpha {alpha} ({} it)", l.axes, info.iterations);
    }

    /// Law: transform and Jacobi-CG (tol 1e-13) agree to 1e-8 relative for all 9×9 axis pairs
    /// in 2D on a 40×33 block (α = 0 and α = 30, h = 0.1) and for every axis operator on every
    /// axis in 3D on a 270×19×3 block (short z merged into the contiguous passes, 9 x tiles),
    /// on a 20×18×17 block (no short axis: five passes, separate y forward/inverse) and on a
    /// 7×17×19 block (short contiguous x: plane mode).
    #[test]
    fn transform_matches_cg() {
        let specs = specs();
        let mut seed = 5000;
        for &sx in &specs {
            for &sy in &specs {
                for alpha in [0.0, 30.0] {
                    seed += 1;
                    check_against_cg(&layout([40, 33, 1], 2, [sx, sy, specs[0]], 0.1), alpha, 1.0, seed);
                }
            }
        }
        for (k, &s) in specs.iter().enumerate() {
            for a in 0..3 {
                let mut axes = [specs[(k + 2) % 9], specs[(k + 5) % 9], specs[(k + 8) % 9]];
                axes[a] = s;
                seed += 1;
                let alpha = if k % 2 == 0 { 0.0 } else { 30.0 };
                check_against_cg(&layout([270, 19, 3], 3, axes, 0.1), alpha, 1.0, seed);
                check_against_cg(
                    &layout([20, 18, 17], 3, axes, 0.1),
                    30.0 - alpha,
                    1.0,
                    seed + 500,
                );
                // Short contiguous x (plane mode: y inside the contiguous passes, z tiles
                // across whole x–y planes, 4 tiles of which the last is partial).
                check_against_cg(&layout([7, 17, 19], 3, axes, 0.1), alpha, 1.0, seed + 900);
            }
        }
    }

    fn solve_in_pool(threads: usize, s: &mut TransformSolver, f: &[f64], alpha: f64) -> Vec<f64> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let mut x = f.to_vec();
        pool.install(|| s.solve(&mut x, alpha, 1.0, true)).unwrap();
        x
    }

    /// Law: a solve gives bitwise the same result in a 1-thread and a 2-thread rayon pool (same
    /// solver reused, and a fresh one), for 2D 150×130 blocks (several tiles and row batches)
    /// and 3D 70×40×8 (dense z), 70×40×20 (five passes) and 10×40×37 (dense contiguous x,
    /// plane mode) blocks, across BC mixes.
    #[test]
    fn thread_count_independent() {
        let specs = specs();
        let cases = [
            layout([150, 130, 1], 2, [specs[1], specs[1], specs[0]], 0.01),
            layout([149, 130, 1], 2, [specs[4], specs[0], specs[0]], 0.01),
            layout([150, 131, 1], 2, [specs[8], specs[7], specs[0]], 0.01),
            layout([70, 40, 8], 3, [specs[2], specs[5], specs[3]], 0.01),
            layout([70, 40, 20], 3, [specs[6], specs[8], specs[1]], 0.01),
            layout([10, 40, 37], 3, [specs[4], specs[1], specs[3]], 0.01),
        ];
        for (c, l) in cases.iter().enumerate() {
            let f = random_data(l, 77 + c as u64);
            let mut s = TransformSolver::new(l.clone()).unwrap();
            let a = solve_in_pool(1, &mut s, &f, 0.0);
            let b = solve_in_pool(2, &mut s, &f, 0.0);
            let mut fresh = TransformSolver::new(l.clone()).unwrap();
            let c2 = solve_in_pool(2, &mut fresh, &f, 0.0);
            for i in 0..f.len() {
                assert_eq!(a[i].to_bits(), b[i].to_bits(), "case {c} entry {i}: 1 vs 2 threads");
                assert_eq!(a[i].to_bits(), c2[i].to_bits(), "case {c} entry {i}: fresh solver");
            }
        }
    }

    /// Law: 2000 repeated solves with the same solver (scratch reused) at n = 100 give bitwise
    /// the first solve's result, for every axis operator on the contiguous and on the strided
    /// axis (guards against state carried in scratch, e.g. rustdct 0.7.1's DST-I bug).
    #[test]
    fn repeated_solves_are_stable() {
        let specs = specs();
        for k in 0..9 {
            let l = layout([100, 100, 1], 2, [specs[k], specs[(k + 1) % 9], specs[0]], 0.01);
            let f = random_data(&l, 300 + k as u64);
            let mut s = TransformSolver::new(l.clone()).unwrap();
            let mut first = f.clone();
            s.solve(&mut first, 1.0, 1.0, false).unwrap();
            let mut x = f.clone();
            for it in 1..2000 {
                x.copy_from_slice(&f);
                s.solve(&mut x, 1.0, 1.0, it % 500 == 0).unwrap();
            }
            assert!(x.iter().zip(&first).all(|(a, b)| a.to_bits() == b.to_bits()), "kind {k} drifted");
        }
    }

    /// Law: invalid layouts and inputs are reported as errors, never panics: one-sided
    /// periodic, sub outside dims, empty sub, ndim 1 or 4, extent > 1 beyond ndim, Node NN with
    /// one unknown, wrong data length, α = β = 0, NaN in f (NonFinite).
    #[test]
    fn invalid_input_is_an_error() {
        let s = specs();
        let good = layout([20, 20, 1], 2, [s[0], s[1], s[0]], 0.1);
        let mut bad = good.clone();
        bad.axes[0].hi = AxisBc::Periodic;
        assert!(matches!(TransformSolver::new(bad), Err(SolveError::PeriodicOneSide { axis: 0, lo: AxisBc::Dirichlet, hi: AxisBc::Periodic })));
        let mut bad = good.clone();
        bad.sub[1] = 2..30;
        assert!(matches!(TransformSolver::new(bad), Err(SolveError::SubRange { axis: 1, start: 2, end: 30, extent: 23 })));
        let mut bad = good.clone();
        bad.sub[0] = 3..3;
        assert!(matches!(TransformSolver::new(bad), Err(SolveError::SubRange { axis: 0, start: 3, end: 3, extent: 23 })));
        for nd in [1, 4] {
            let mut bad = good.clone();
            bad.ndim = nd;
            assert!(matches!(TransformSolver::new(bad), Err(SolveError::Dimension { ndim }) if ndim == nd));
        }
        let mut bad = good.clone();
        bad.dims[2] = 2;
        assert!(matches!(TransformSolver::new(bad), Err(SolveError::ExtentBeyondDimension { axis: 2, ndim: 2, extent: 2, .. })));
        let bad = layout([1, 20, 1], 2, [s[5], s[1], s[0]], 0.1);
        assert!(matches!(TransformSolver::new(bad), Err(SolveError::TooFewUnknowns { axis: 0, unknowns: 1 })));
        let mut solver = TransformSolver::new(good.clone()).unwrap();
        let mut short = vec![0.0; 10];
        assert!(matches!(solver.solve(&mut short, 1.0, 1.0, false), Err(SolveError::LengthMismatch { what: "data", expected: 529, got: 10, .. })));
        let mut f = random_data(&good, 1);
        assert!(matches!(solver.solve(&mut f, 0.0, 0.0, false), Err(SolveError::Coefficients { alpha: 0.0, beta: 0.0, .. })));
        f[2 + 23 * 5] = f64::NAN;
        assert!(matches!(solver.solve(&mut f, 1.0, 1.0, false), Err(SolveError::NonFinite)));
        let mut f = random_data(&good, 1);
        f[2 + 23 * 5] = f64::NAN;
        assert!(matches!(cg_solve(&good, &mut f, 1.0, 1.0, CgParams::default()), Err(SolveError::NonFinite)));
    }
}

#[cfg(test)]
mod timing {
    use super::*;
    use crate::solver::{AxisBc, AxisSpec, Location};

    /// Manual timing aid (ignored): `DLM_CASE=p|u|3 cargo test -p dlm-core timing -- --ignored`.
    #[test]
    #[ignore]
    fn timing_breakdown() {
        let cn = AxisSpec { location: Location::Center, lo: AxisBc::Neumann, hi: AxisBc::Neumann };
        let cd = AxisSpec { location: Location::Center, lo: AxisBc::Dirichlet, hi: AxisBc::Dirichlet };
        let nd = AxisSpec { location: Location::Node, lo: AxisBc::Dirichlet, hi: AxisBc::Dirichlet };
        let h = 1.0 / 1536.0;
        let case = std::env::var("DLM_CASE").unwrap_or_else(|_| "p".into());
        let l = match case.as_str() {
            "u" => SolveLayout { dims: [1537, 2304, 1], sub: [1..1536, 0..2304, 0..1], ndim: 2, h, axes: [nd, cd, cd] },
            "3" => SolveLayout { dims: [650, 297, 10], sub: [0..650, 0..297, 0..10], ndim: 3, h, axes: [cn, cn, cn] },
            _ => SolveLayout { dims: [1536, 2304, 1], sub: [0..1536, 0..2304, 0..1], ndim: 2, h, axes: [cn, cn, cn] },
        };
        let n: usize = l.dims.iter().product();
        let f: Vec<f64> = (0..n).map(|i| (i as f64 * 0.618).sin()).collect();
        let mut s = TransformSolver::new(l.clone()).unwrap();
        let mut x = f.clone();
        s.solve(&mut x, 0.0, 1.0, false).unwrap();
        let reps = 10;
        let mut best = [f64::INFINITY; 5];
        let mut cpu = [f64::INFINITY; 5];
        let threads: usize = std::env::var("DLM_THREADS").ok().and_then(|v| v.parse().ok()).unwrap_or(1);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).use_current_thread().build().unwrap();
        let cpu_ns = || -> f64 {
            let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap();
            s.split_whitespace().next().unwrap().parse::<f64>().unwrap() * 1e-6
        };
        pool.install(|| {
            for _ in 0..reps {
                x.copy_from_slice(&f);
                let nd = s.layout.ndim;
                let last = s.fused;
                let zero = [0.0];
                let lam_o = if nd == 3 {
                    &s.plans[3 - last].lambda[..]
                } else {
                    &zero[..]
                };
                let divide = Divide {
                    lam_x: &s.plans[0].lambda,
                    lam_o,
                    lam: &s.plans[last].lambda,
                    alpha: 0.0,
                    bc: 1.0,
                    scale: s.scale,
                    singular: true,
                };
                let ctx = Ctx {
                    m: s.grid.m,
                    plans: &s.plans,
                    pool: &s.pool,
                    scratch_size: s.scratch_size,
                    tile_len: s.tile_len,
                    merged: s.merged,
                    plane: s.plane,
                };
                let mid = (nd == 3 && s.merged.is_none() && !s.plane) as usize;
                let c0 = cpu_ns();
                let t0 = std::time::Instant::now();
                ctx.forward_contiguous(&l, &x, &mut s.work);
                let t1 = std::time::Instant::now();
                let c1 = cpu_ns();
                for _ in 0..mid {
                    ctx.strided(&mut s.work, 1, Mode::Forward);
                }
                let t2 = std::time::Instant::now();
                let c2 = cpu_ns();
                ctx.strided(&mut s.work, last, Mode::Fused(divide));
                let t3 = std::time::Instant::now();
                let c3 = cpu_ns();
                for _ in 0..mid {
                    ctx.strided(&mut s.work, 1, Mode::Inverse);
                }
                let t4 = std::time::Instant::now();
                let c4 = cpu_ns();
                ctx.inverse_contiguous(&l, &mut s.work, &mut x);
                let t5 = std::time::Instant::now();
                let c5 = cpu_ns();
                let ts = [t0, t1, t2, t3, t4, t5];
                let cs = [c0, c1, c2, c3, c4, c5];
                for i in 0..5 {
                    best[i] = best[i].min((ts[i + 1] - ts[i]).as_secs_f64() * 1e3);
                    cpu[i] = cpu[i].min(cs[i + 1] - cs[i]);
                }
            }
        });
        eprintln!("case {case} main-thread cpu ms: {cpu:.1?}");
        eprintln!("case {case}: x-fwd {:.1} | mid-fwd {:.1} | fused {:.1} | mid-inv {:.1} | x-inv {:.1} ms (min of {reps})", best[0], best[1], best[2], best[3], best[4]);
    }
}

/// Group compact rows (in compact order, `m1 × m2` of them) by the coordinate other than axis
/// `b`; each group is ordered along `b`.
fn group_rows<'w>(rows: impl Iterator<Item = &'w mut [f64]>, m1: usize, m2: usize, b: usize) -> Vec<Vec<&'w mut [f64]>> {
    let (ngroups, len) = if b == 2 { (m1, m2) } else { (m2, m1) };
    let mut groups: Vec<Vec<&mut [f64]>> = (0..ngroups).map(|_| Vec::with_capacity(len)).collect();
    for (r, row) in rows.enumerate() {
        groups[if b == 2 { r % m1 } else { r / m1 }].push(row);
    }
    groups
}

/// `rows ← M · rows` for a dense m×m matrix across `m = rows.len()` whole rows.
fn dense_rows_in_place(mat: &[f64], rows: &mut [&mut [f64]], tmp: &mut [f64]) {
    let w = rows[0].len();
    let m = rows.len();
    let tmp = &mut tmp[..m * w];
    dense_rows(mat, rows, w, tmp);
    for (k, row) in rows.iter_mut().enumerate() {
        row.copy_from_slice(&tmp[k * w..(k + 1) * w]);
    }
}
