//! The transform solve of [`TransformSolver`] on slabs held by several ranks.
//!
//! The solve is the serial one's passes, run on the lines a rank holds, with two distributed
//! transposes between them (the pencil scheme of 2DECOMP&FFT as used by CaNS and AFiD, reduced
//! to slabs). Compact indices: the block of unknowns `m[0] × m[1] × m[2]`, x fastest.
//!
//! 1. Every rank holds a **slab**: all lines along the axes other than the *slab axis*, for its
//!    share ([`share`]) of the slab axis. It runs the serial contiguous pass (x, and the merged
//!    dense axis or the x–y planes where the serial solver does) and, in 3D without a short
//!    axis, the strided y forward pass, on its slab.
//! 2. **Transpose** (one all-to-all): rank `p` sends rank `q` the part of its slab in `q`'s share
//!    of the *split axis*; afterwards each rank holds whole lines along the slab axis for its
//!    share of the split axis.
//! 3. The serial fused pass (forward transform along the slab axis, divide by the eigenvalues,
//!    inverse) on those lines, with the eigenvalues of the split axis taken at the rank's
//!    offset, and the singular mode zeroed by the rank that holds mode 0.
//! 4. The transpose undone (one all-to-all), the remaining inverse passes on the slab, and the
//!    solution slabs **gathered** on every rank (one all-gather): callers keep whole arrays.
//!
//! | serial plan (`transform.rs`) | slab axis | split axis |
//! |---|---|---|
//! | 2D | y | x |
//! | 3D, short (dense) y merged into the x passes | z | x |
//! | 3D, short z merged into the x passes | y | x |
//! | 3D, short contiguous x (planes), or no short axis | z | y |
//!
//! The slab axis is always the serial solver's fused axis. Each line meets the same kernels
//! with the same data and eigenvalues as in the serial solve, so the result is bitwise the
//! serial one for every rank count (tested with [`crate::parallel::ThreadComm`]).

use super::line::LinePlan;
use super::{Ctx, Divide, Mode, Scratch, TransformSolver, check_solve, verified};
use crate::parallel::{Comm, share};
use crate::solver::cg::{Grid, gather, scatter};
use crate::solver::{SolveError, SolveInfo, SolveLayout};
use std::ops::Range;
use std::sync::{Arc, Mutex};

/// [`TransformSolver`]'s solve with the work split among the ranks of a [`Comm`] (see the
/// module doc). Every rank passes the whole array and gets the whole solution.
pub struct SlabTransformSolver {
    layout: SolveLayout,
    grid: Grid,
    plans: Vec<LinePlan>,
    fused: usize,
    merged: Option<usize>,
    plane: bool,
    scale: f64,
    /// The axis split before the transpose (the fused axis).
    slab: usize,
    /// The axis split after it.
    split: usize,
    /// Every rank's share of the slab axis (compact indices).
    slabs: Vec<Range<usize>>,
    /// Every rank's share of the split axis.
    splits: Vec<Range<usize>>,
    /// This rank's slab, compact (extents [`Self::slab_extents`]).
    pre: Vec<f64>,
    /// This rank's lines after the transpose (extents [`Self::split_extents`]).
    post: Vec<f64>,
    send: Vec<f64>,
    recv: Vec<f64>,
    /// Copies of `f` and of the solution for verify (allocated on first use).
    rhs: Vec<f64>,
    full: Vec<f64>,
    scratch_size: super::ScratchSize,
    tile_len: usize,
    pool: Vec<Mutex<Scratch>>,
    comm: Arc<dyn Comm>,
}

impl SlabTransformSolver {
    /// Plan the solve of `layout` on the ranks of `comm`. Every rank must hold at least one
    /// unknown along the slab and the split axis: more ranks than that is
    /// [`SolveError::TooManyRanks`].
    pub fn new(layout: SolveLayout, comm: Arc<dyn Comm>) -> Result<Self, SolveError> {
        let TransformSolver { layout, grid, plans, fused, merged, plane, scale, scratch_size, tile_len, .. } =
            TransformSolver::new(layout)?;
        let (slab, split) = match (layout.ndim, merged) {
            (2, _) => (1, 0),
            (_, Some(2)) => (1, 0),
            (_, Some(_)) => (2, 0),
            _ => (2, 1),
        };
        debug_assert_eq!(slab, fused, "the slab axis is the fused axis");
        let size = comm.size();
        for a in [slab, split] {
            if grid.m[a] < size {
                return Err(SolveError::TooManyRanks { axis: a, unknowns: grid.m[a], ranks: size });
            }
        }
        let slabs: Vec<_> = (0..size).map(|r| share(grid.m[slab], size, r)).collect();
        let splits: Vec<_> = (0..size).map(|r| share(grid.m[split], size, r)).collect();
        let mut s = Self {
            layout,
            grid,
            plans,
            fused,
            merged,
            plane,
            scale,
            slab,
            split,
            slabs,
            splits,
            pre: Vec::new(),
            post: Vec::new(),
            send: Vec::new(),
            recv: Vec::new(),
            rhs: Vec::new(),
            full: Vec::new(),
            scratch_size,
            tile_len,
            pool: Vec::new(),
            comm,
        };
        let n = |m: [usize; 3]| m.iter().product::<usize>();
        s.pre = vec![0.0; n(s.slab_extents())];
        s.post = vec![0.0; n(s.split_extents())];
        let most = s.pre.len().max(s.post.len());
        s.send = vec![0.0; most];
        s.recv = vec![0.0; most];
        Ok(s)
    }

    /// The layout this solver was planned for.
    pub fn layout(&self) -> &SolveLayout {
        &self.layout
    }

    /// Values this rank sends in one transpose (to itself included): its slab.
    pub fn transpose_values(&self) -> usize {
        self.pre.len()
    }

    fn me(&self) -> usize {
        self.comm.rank()
    }

    /// Extents of this rank's slab.
    fn slab_extents(&self) -> [usize; 3] {
        let mut m = self.grid.m;
        m[self.slab] = self.slabs[self.me()].len();
        m
    }

    /// Extents of this rank's lines after the transpose.
    fn split_extents(&self) -> [usize; 3] {
        let mut m = self.grid.m;
        m[self.split] = self.splits[self.me()].len();
        m
    }

    /// The layout of rank `r`'s slab inside the caller's array.
    fn slab_layout(&self, r: usize) -> SolveLayout {
        let mut l = self.layout.clone();
        let s = self.layout.sub[self.slab].start;
        l.sub[self.slab] = s + self.slabs[r].start..s + self.slabs[r].end;
        l
    }

    fn ctx(&self, m: [usize; 3]) -> Ctx<'_> {
        Ctx {
            m,
            plans: &self.plans,
            pool: &self.pool,
            scratch_size: self.scratch_size,
            tile_len: self.tile_len,
            merged: self.merged,
            plane: self.plane,
        }
    }

    /// As [`TransformSolver::solve`], collectively: every rank calls it with the same whole
    /// `data` (and coefficients) and every rank gets the whole solution. Errors are the same on
    /// every rank.
    pub fn solve(&mut self, data: &mut [f64], alpha: f64, beta: f64, verify: bool) -> Result<SolveInfo, SolveError> {
        self.solve_inner(data, alpha, beta, verify, true)
    }

    /// The axis of the caller's array this rank's share is taken along (the slab axis).
    pub fn slab_axis(&self) -> usize {
        self.slab
    }

    /// As [`Self::solve`] without the gather and without verification: `data` need hold `f`
    /// only on this rank's slab of the unknowns (rank `r` holds the unknowns
    /// `sub[slab].start + share(m, N, r)` along the slab axis, all others along the other
    /// axes), and on return holds the solution there; nothing else of `data` is read or
    /// written. Collective.
    pub fn solve_slab(&mut self, data: &mut [f64], alpha: f64, beta: f64) -> Result<SolveInfo, SolveError> {
        self.solve_inner(data, alpha, beta, false, false)
    }

    fn solve_inner(&mut self, data: &mut [f64], alpha: f64, beta: f64, verify: bool, gather: bool) -> Result<SolveInfo, SolveError> {
        check_solve(&self.layout, data, alpha, beta, verify.then_some(&mut self.rhs), self.grid.len())?;
        let threads = rayon::current_num_threads();
        while self.pool.len() < threads {
            self.pool.push(Mutex::new(Scratch { line: self.scratch_size.alloc(), tile: vec![0.0; self.tile_len] }));
        }
        let me = self.me();
        let nd = self.layout.ndim;
        let middle = (nd == 3 && self.merged.is_none() && !self.plane).then_some(1);
        let (pm, qm) = (self.slab_extents(), self.split_extents());
        let local = self.slab_layout(me);

        // 1. The passes before the fused axis, on this rank's slab.
        let mut pre = std::mem::take(&mut self.pre);
        {
            let ctx = self.ctx(pm);
            ctx.forward_contiguous(&local, data, &mut pre);
            if let Some(a) = middle {
                ctx.strided(&mut pre, a, Mode::Forward);
            }
        }
        // 2.–3. Transpose, the fused pass on whole lines along the slab axis, transpose back.
        let mut post = std::mem::take(&mut self.post);
        self.transpose(&pre, &mut post, true);
        {
            let split = self.splits[me].clone();
            let other = if nd == 3 { 3 - self.fused } else { 0 };
            let zero = [0.0];
            let lam_x = if self.split == 0 { &self.plans[0].lambda[split.clone()] } else { &self.plans[0].lambda[..] };
            let lam_o = match nd {
                3 if self.split == other => &self.plans[other].lambda[split.clone()],
                3 => &self.plans[other].lambda[..],
                _ => &zero[..],
            };
            let divide = Divide {
                lam_x,
                lam_o,
                lam: &self.plans[self.fused].lambda,
                alpha,
                bc: beta * self.grid.inv_h2,
                scale: self.scale,
                // The all-constant mode is (0, 0, 0): only the rank holding split index 0 has it.
                singular: self.grid.singular(alpha) && split.start == 0,
            };
            self.ctx(qm).strided(&mut post, self.fused, Mode::Fused(divide));
        }
        self.transpose(&post, &mut pre, false);
        self.post = post;
        // 4. The inverse passes on the slab, then every rank's slab to every rank.
        let finite = {
            let ctx = self.ctx(pm);
            if let Some(a) = middle {
                ctx.strided(&mut pre, a, Mode::Inverse);
            }
            ctx.inverse_contiguous(&local, &mut pre, data)
        };
        self.pre = pre;
        if !self.comm.all_and(finite) {
            return Err(SolveError::NonFinite);
        }
        if !gather {
            return Ok(SolveInfo { iterations: 1, residual: None });
        }
        self.gather_slabs(data);
        if !verify {
            return Ok(SolveInfo { iterations: 1, residual: None });
        }
        // Every rank holds the whole solution: each computes the residual as one rank does.
        self.full.resize(self.grid.len(), 0.0);
        verified(&self.grid, &self.layout, data, &mut self.full, &self.rhs, (alpha, beta))
    }

    /// Slab (`forward`) to split lines, or back: one all-to-all.
    fn transpose(&mut self, src: &[f64], dst: &mut [f64], forward: bool) {
        let (me, size) = (self.me(), self.comm.size());
        let m = self.grid.m;
        let (pm, qm) = (self.slab_extents(), self.split_extents());
        let mut pre_origin = [0; 3];
        pre_origin[self.slab] = self.slabs[me].start;
        let mut post_origin = [0; 3];
        post_origin[self.split] = self.splits[me].start;
        // The block exchanged between this rank and rank q, in compact indices.
        let block = |q: usize, mine_is_slab: bool| {
            let mut r = [0..m[0], 0..m[1], 0..m[2]];
            let (s, t) = if mine_is_slab { (me, q) } else { (q, me) };
            r[self.slab] = self.slabs[s].clone();
            r[self.split] = self.splits[t].clone();
            r
        };
        let count = |r: &[Range<usize>; 3]| r.iter().map(|x| x.len()).product::<usize>();
        let (src_m, src_o, dst_m, dst_o) =
            if forward { (pm, pre_origin, qm, post_origin) } else { (qm, post_origin, pm, pre_origin) };
        // The block that stays on this rank is copied directly; the others go through the
        // all-to-all (nothing to and from itself).
        let mut send_counts = Vec::with_capacity(size);
        let mut recv_counts = Vec::with_capacity(size);
        let (mut at, mut incoming) = (0, 0);
        for q in 0..size {
            let r = block(q, forward);
            if q == me {
                copy_block(src, src_m, src_o, dst, dst_m, dst_o, &r);
                send_counts.push(0);
                recv_counts.push(0);
                continue;
            }
            at += pack_block(src, src_m, src_o, &r, &mut self.send[at..]);
            send_counts.push(count(&r));
            let n = count(&block(q, !forward));
            recv_counts.push(n);
            incoming += n;
        }
        self.comm.all_to_all(&self.send[..at], &send_counts, &mut self.recv[..incoming], &recv_counts);
        let mut at = 0;
        for q in (0..size).filter(|&q| q != me) {
            at += unpack_block(&self.recv[at..], dst, dst_m, dst_o, &block(q, !forward));
        }
        debug_assert_eq!(at, incoming);
    }

    /// Every rank's solution slab into the whole array (one all-gather).
    fn gather_slabs(&mut self, data: &mut [f64]) {
        let size = self.comm.size();
        let layouts: Vec<SolveLayout> = (0..size).map(|r| self.slab_layout(r)).collect();
        let counts: Vec<usize> = layouts.iter().map(|l| l.sub.iter().map(|r| r.len()).product()).collect();
        let me = self.me();
        let mine = &mut self.send[..counts[me]];
        gather(&layouts[me], data, mine);
        let total: usize = counts.iter().sum();
        if self.full.len() < total {
            self.full.resize(total, 0.0);
        }
        self.comm.all_gather(&self.send[..counts[me]], &mut self.full[..total], &counts);
        let mut at = 0;
        for (r, l) in layouts.iter().enumerate() {
            if r != me {
                scatter(l, &self.full[at..at + counts[r]], data);
            }
            at += counts[r];
        }
    }
}

/// Offsets of the x segments of block `r` (compact global indices) in a compact array of
/// extents `am` holding global indices from `ao` on, in x-fastest order; the segment width.
fn segments(am: [usize; 3], ao: [usize; 3], r: &[Range<usize>; 3]) -> (impl Iterator<Item = usize>, usize) {
    let (r1, r2, x) = (r[1].clone(), r[2].clone(), r[0].start - ao[0]);
    let it = r2.flat_map(move |k| r1.clone().map(move |j| x + am[0] * ((j - ao[1]) + am[1] * (k - ao[2]))));
    (it, r[0].len())
}

/// Block `r` of the compact array `a` into `buf`, x fastest; returns the values copied.
fn pack_block(a: &[f64], am: [usize; 3], ao: [usize; 3], r: &[Range<usize>; 3], buf: &mut [f64]) -> usize {
    let (segs, w) = segments(am, ao, r);
    let mut at = 0;
    for s in segs {
        buf[at..at + w].copy_from_slice(&a[s..s + w]);
        at += w;
    }
    at
}

/// Block `r` of the compact array `a` into the same block of the compact array `b` (extents
/// `bm`, origin `bo`): [`pack_block`] and [`unpack_block`] without the buffer.
fn copy_block(a: &[f64], am: [usize; 3], ao: [usize; 3], b: &mut [f64], bm: [usize; 3], bo: [usize; 3], r: &[Range<usize>; 3]) {
    let (from, w) = segments(am, ao, r);
    let (to, _) = segments(bm, bo, r);
    for (s, t) in from.zip(to) {
        b[t..t + w].copy_from_slice(&a[s..s + w]);
    }
}

/// `buf` into block `r` of the compact array `a` (the inverse of [`pack_block`]).
fn unpack_block(buf: &[f64], a: &mut [f64], am: [usize; 3], ao: [usize; 3], r: &[Range<usize>; 3]) -> usize {
    let (segs, w) = segments(am, ao, r);
    let mut at = 0;
    for s in segs {
        a[s..s + w].copy_from_slice(&buf[at..at + w]);
        at += w;
    }
    at
}

#[cfg(test)]
mod tests {
    use super::super::tests::{layout, random_data, specs};
    use super::*;
    use crate::parallel::ThreadComm;

    /// Solve `f` on `ranks` thread-ranks; every rank's whole array.
    fn solve_on(ranks: usize, l: &SolveLayout, f: &[f64], alpha: f64, verify: bool) -> Vec<Vec<f64>> {
        std::thread::scope(|s| {
            let handles: Vec<_> = ThreadComm::group(ranks)
                .into_iter()
                .map(|c| {
                    let (l, f) = (l.clone(), f.to_vec());
                    s.spawn(move || {
                        let mut solver = SlabTransformSolver::new(l, Arc::new(c)).unwrap();
                        let mut x = f.clone();
                        // Twice: the second solve reuses the buffers of the first.
                        solver.solve(&mut x, alpha, 1.0, verify).unwrap();
                        let mut x = f;
                        solver.solve(&mut x, alpha, 1.0, verify).unwrap();
                        x
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        })
    }

    /// Law: on 1, 2, 3 and 4 ranks the slab solver's whole array (margins included) is bitwise
    /// the serial [`TransformSolver`]'s on every rank, for each serial plan: 2D (FFT and dense
    /// y), 3D with dense y merged, dense z merged, short contiguous x (planes) and no short
    /// axis (five passes); singular (α = 0, all Neumann/periodic) and regular cases, uneven
    /// shares.
    #[test]
    fn slabs_match_serial_bitwise() {
        let s = specs();
        let (nn, per, dd) = (s[1], s[8], s[0]);
        let cases = [
            (layout([37, 29, 1], 2, [nn, nn, dd], 0.1), 0.0),
            (layout([37, 29, 1], 2, [s[4], per, dd], 0.1), 3.0),
            (layout([41, 11, 1], 2, [per, s[6], dd], 0.1), 0.0),
            (layout([23, 9, 13], 3, [nn, nn, nn], 0.1), 0.0),
            (layout([23, 19, 7], 3, [s[5], s[2], per], 0.1), 2.0),
            (layout([6, 19, 23], 3, [nn, per, nn], 0.1), 0.0),
            (layout([21, 18, 19], 3, [s[3], s[7], s[1]], 0.1), 1.0),
            (layout([21, 18, 19], 3, [nn, nn, nn], 0.1), 0.0),
        ];
        for (c, (l, alpha)) in cases.iter().enumerate() {
            let f = random_data(l, 40 + c as u64);
            let mut serial = f.clone();
            TransformSolver::new(l.clone()).unwrap().solve(&mut serial, *alpha, 1.0, true).unwrap();
            for ranks in 1..=4 {
                for (r, x) in solve_on(ranks, l, &f, *alpha, c % 2 == 0).iter().enumerate() {
                    let diff = x.iter().zip(&serial).position(|(a, b)| a.to_bits() != b.to_bits());
                    assert_eq!(diff, None, "case {c} ({:?}): {ranks} ranks, rank {r} differs from serial", l.sub);
                }
            }
        }
    }

    /// Law: more ranks than unknowns along the slab or split axis is an error naming the counts.
    #[test]
    fn too_many_ranks_is_an_error() {
        let s = specs();
        let l = layout([20, 3, 1], 2, [s[1], s[1], s[0]], 0.1);
        let comm = ThreadComm::group(4).remove(0);
        let e = SlabTransformSolver::new(l, Arc::new(comm)).err().expect("refused");
        assert!(matches!(e, SolveError::TooManyRanks { axis: 1, unknowns: 3, ranks: 4 }), "{e}");
        assert!(e.to_string().contains("4 ranks") && e.to_string().contains("only 3 unknowns"), "{e}");
    }
}
