//! Relaxation solver of `(αI − βΔ_h) x = f` for operators close to the identity, with all
//! sweeps done in one pass over memory (temporal blocking).
//!
//! **Iteration.** With the operator of [`super::cg`] written as `A = d(I − M)`, `d = α + 2·D·b`,
//! `b = β/h²`, `M = (b/d)·N` and `N x` the sum of the 2·D neighbours of each unknown (ghost
//! values by the same rules as `cg.rs`, so a Center–Dirichlet side contributes `−x₀`), Jacobi's
//! iteration is
//!
//! ```text
//! x₀ = f/d,   x_{k+1} = f/d + M x_k,   k = 0..K−1.
//! ```
//!
//! Its residual is exactly `r_K = f − A x_K = M^{K+1} f` (in exact arithmetic: `A` and `M`
//! commute). `N = 2D·I + h²Δ_h` has its eigenvalues in `[−2D, 2D]` (each 1D `−h²Δ` has them in
//! `[0, 4]`, `line.rs`) and is self-adjoint in the `W`-inner product of `cg.rs`, so
//! `‖M‖_W ≤ q = 2D·b/d` and
//!
//! ```text
//! ‖r_K‖₂ / ‖f‖₂ ≤ C q^{K+1},   C = 2^{n/2},
//! ```
//!
//! with `n` the number of axes with a Node–Neumann side (weights ½ there, `‖v‖₂² ≤ 2ⁿ‖v‖²_W`).
//! [`RelaxSolver::sweeps_for`] takes the smallest `K` that meets a tolerance by this bound. For
//! the Crank–Nicolson step of the seed's S1 grid (`νΔt/h² ≈ 0.002`, so `q ≈ 0.0063`), `K = 5`
//! sweeps reach 1e-13.
//!
//! **One pass.** The unknowns are processed plane by plane along the slowest active axis (z in
//! 3D, y in 2D). Plane `z` of iterate `k` needs planes `z−1, z, z+1` of iterate `k−1`, so a
//! wavefront runs all `K` sweeps and the residual at once: at step `t`, iterate `k` computes
//! plane `t − k`. Each iterate keeps its last three planes (padded by one ghost cell in each
//! in-plane direction) in a per-thread ring; a 10 × 297 plane is 24 KB, so the whole pipeline
//! (K + 1 rings of 3 planes plus K + 2 planes of `f`) stays in L2 cache and the data are read
//! and written once. The last stage computes the true residual `f − A x_K` of the result (the
//! same arithmetic as a sweep) and writes `x_K` over `f`. [`RelaxSolver::solve`] returns that
//! residual and fails with [`SolveError::Tolerance`] if it exceeds the tolerance.
//!
//! **Parallelism.** The planes are split into chunks, one task each; a chunk also computes the
//! `K + 1 − k` planes of iterate `k` beyond each of its ends (overlapped tiling), from copies of
//! the neighbouring chunks' `f` taken before any chunk writes. Every plane of every iterate is
//! computed by the same operations from the same inputs whatever the chunking, so the result,
//! and the residual (per-plane sums added in plane order), do not depend on the thread count.

use super::cg::{Grid, Nb, check_len};
use super::{AxisBc, Location, SolveError, SolveInfo, SolveLayout};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::Mutex;

/// No more sweeps than this are planned (the transform solve is far cheaper long before).
pub const MAX_SWEEPS: usize = 1000;

/// Relaxation solver of `(αI − βΔ_h)x = f` for one layout (see the module docs).
pub struct RelaxSolver {
    layout: SolveLayout,
    geo: Geo,
    /// Per chunk: copies of the `f` planes beyond its ends (compact rows).
    halos: Vec<Vec<f64>>,
    /// One scratch per rayon worker index.
    pool: Vec<Mutex<Scratch>>,
}

/// Plane geometry and data addressing.
#[derive(Clone, Debug)]
struct Geo {
    /// 2 or 3.
    nd: usize,
    /// Unknowns per row (axis 0).
    m0: usize,
    /// Rows per plane (axis 1 in 3D, 1 in 2D).
    rows: usize,
    /// Planes (the slowest active axis).
    planes: usize,
    /// Padded row length `m0 + 2`.
    e0: usize,
    /// Padded plane length.
    plen: usize,
    /// First padded row holding unknowns (1 in 3D: a ghost row below; 0 in 2D).
    off1: usize,
    /// Ghost rules along x, y (3D) and the plane axis.
    x: [Nb; 2],
    y: [Nb; 2],
    z: [Nb; 2],
    /// The plane axis is periodic.
    periodic: bool,
    /// Number of active axes with a Node–Neumann side.
    node_neumann: usize,
    /// Data offset of the block's first unknown, and strides between rows and planes.
    base: usize,
    row_stride: usize,
    plane_stride: usize,
}

impl Geo {
    /// The padded-plane index range the sweeps compute (unknown rows, pad columns included).
    fn span(&self) -> Range<usize> {
        self.off1 * self.e0 + 1..(self.off1 + self.rows - 1) * self.e0 + self.m0 + 1
    }

    /// Padded index of the first unknown of row `j`.
    fn row(&self, j: usize) -> usize {
        (j + self.off1) * self.e0 + 1
    }

    /// Data offset of row `j` of plane `z`.
    fn data(&self, j: usize, z: usize) -> usize {
        self.base + j * self.row_stride + z * self.plane_stride
    }

    /// Fill the ghost cells of a padded plane from its unknowns (x, then whole y rows).
    fn fill_ghosts(&self, p: &mut [f64]) {
        let val = |nb: Nb, v: f64| if nb.fac == 0.0 { 0.0 } else { nb.fac * v };
        for j in 0..self.rows {
            let r = self.row(j);
            p[r - 1] = val(self.x[0], p[r + self.x[0].idx]);
            p[r + self.m0] = val(self.x[1], p[r + self.x[1].idx]);
        }
        if self.nd == 3 {
            let e0 = self.e0;
            for (dst, nb) in [(0, self.y[0]), (self.rows + 1, self.y[1])] {
                let src = (nb.idx + 1) * e0;
                for i in 0..e0 {
                    p[dst * e0 + i] = val(nb, p[src + i]);
                }
            }
        }
    }
}

/// Per-thread pipeline storage.
#[derive(Default)]
struct Scratch {
    /// Iterates 0..=K: three padded planes each (slot = plane mod 3).
    rings: Vec<Vec<f64>>,
    /// Virtual plane index held by each ring slot (checked in debug builds).
    tags: Vec<[i64; 3]>,
    /// `f`, `K + 2` padded planes (pads stay 0).
    f: Vec<f64>,
    /// Ghost planes below and above the block.
    ghost: [Vec<f64>; 2],
    /// Residual of one plane.
    res: Vec<f64>,
}

/// The chunk's stage ranges: iterate `s` (0..=R, R = residual stage) covers `lo[s]..hi[s]`.
struct Stages {
    lo: Vec<i64>,
    hi: Vec<i64>,
}

impl Stages {
    fn new(geo: &Geo, z: Range<usize>, r: usize) -> Self {
        let mp = geo.planes as i64;
        let (z0, z1) = (z.start as i64, z.end as i64);
        let clip = |v: i64| if geo.periodic { v } else { v.clamp(0, mp) };
        let lo = (0..=r).map(|s| clip(z0 - (r - s) as i64)).collect();
        let hi = (0..=r).map(|s| clip(z1 + (r - s) as i64)).collect();
        Self { lo, hi }
    }
}

impl RelaxSolver {
    /// Set up for `layout` (validated as for the other solvers).
    pub fn new(layout: SolveLayout) -> Result<Self, SolveError> {
        let grid = Grid::new(&layout)?;
        let nd = layout.ndim;
        let pa = nd - 1;
        let m0 = grid.m[0];
        let rows = if nd == 3 { grid.m[1] } else { 1 };
        let e0 = m0 + 2;
        let off1 = usize::from(nd == 3);
        let plen = e0 * (rows + 2 * off1);
        let [d0, d1, _] = layout.dims;
        let s = &layout.sub;
        let node_neumann = (0..nd)
            .filter(|&a| {
                let ax = &layout.axes[a];
                ax.location == Location::Node && (ax.lo == AxisBc::Neumann || ax.hi == AxisBc::Neumann)
            })
            .count();
        let nbs = |a: usize| [grid.ax[a].lo, grid.ax[a].hi];
        let geo = Geo {
            nd,
            m0,
            rows,
            planes: grid.m[pa],
            e0,
            plen,
            off1,
            x: nbs(0),
            y: if nd == 3 { nbs(1) } else { [Nb { idx: 0, fac: 0.0 }; 2] },
            z: nbs(pa),
            periodic: layout.axes[pa].lo == AxisBc::Periodic,
            node_neumann,
            base: s[0].start + d0 * (s[1].start + d1 * s[2].start),
            row_stride: d0,
            plane_stride: if nd == 3 { d0 * d1 } else { d0 },
        };
        Ok(Self { layout, geo, halos: Vec::new(), pool: Vec::new() })
    }

    /// The layout this solver was set up for.
    pub fn layout(&self) -> &SolveLayout {
        &self.layout
    }

    /// The contraction bound `q = 2D·b/(α + 2D·b)`, `b = β/h²`, of the iteration; `None`
    /// unless `α > 0`, `β ≥ 0` (both finite), i.e. unless the iteration converges.
    pub fn contraction(&self, alpha: f64, beta: f64) -> Option<f64> {
        if !(alpha.is_finite() && beta.is_finite() && alpha > 0.0 && beta >= 0.0) {
            return None;
        }
        let b = beta / (self.layout.h * self.layout.h);
        let off = 2.0 * self.geo.nd as f64 * b;
        Some(off / (alpha + off))
    }

    /// Bytes of the per-thread pipeline for `sweeps` sweeps: `K + 1` rings of three padded
    /// planes and `K + 2` planes of `f`. Relaxation is fast while this stays in the L2 cache.
    pub fn pipeline_bytes(&self, sweeps: usize) -> usize {
        (3 * (sweeps + 1) + sweeps + 2) * self.geo.plen * std::mem::size_of::<f64>()
    }

    /// The fewest sweeps `K` whose residual bound `C q^{K+1}` (module docs) is at most `tol`;
    /// `None` if the iteration does not converge or needs more than [`MAX_SWEEPS`].
    pub fn sweeps_for(&self, alpha: f64, beta: f64, tol: f64) -> Option<usize> {
        let q = self.contraction(alpha, beta)?;
        if !(tol > 0.0 && tol.is_finite()) || q >= 1.0 {
            return None;
        }
        let c = 2f64.powi(self.geo.node_neumann as i32).sqrt();
        if q == 0.0 || c * q <= tol {
            return Some(0);
        }
        // Smallest n = K + 1 with c q^n ≤ tol.
        let n = ((tol / c).ln() / q.ln()).ceil();
        let k = n as usize - 1;
        (n.is_finite() && k <= MAX_SWEEPS).then_some(k)
    }

    /// Solve in place by `sweeps` Jacobi sweeps in one pass (module docs): `data` (extents
    /// `layout.dims`) holds `f` on `layout.sub` on entry and `x` on exit; entries outside it are
    /// neither read nor written. Returns the true relative residual `‖f − A x‖₂/‖f‖₂` (absolute
    /// if `f = 0`), and [`SolveError::Tolerance`] if it exceeds `tol` (`x` is written anyway).
    /// Needs `α > 0`, `β ≥ 0` ([`SolveError::Coefficients`] otherwise); a non-finite value gives
    /// [`SolveError::NonFinite`].
    pub fn solve(&mut self, data: &mut [f64], alpha: f64, beta: f64, sweeps: usize, tol: f64) -> Result<SolveInfo, SolveError> {
        let sums = self.solve_planes(data, alpha, beta, sweeps, 0..self.geo.planes)?;
        Self::conclude(&sums, sweeps, tol)
    }

    /// Planes of the slowest active axis (compact: plane 0 is `sub.start` of that axis).
    pub fn planes(&self) -> usize {
        self.geo.planes
    }

    /// The outcome of a solve from its per-plane sums `(‖r‖², ‖f‖²)` of every plane, in plane
    /// order (added in that order, as [`Self::solve`] does).
    pub fn conclude(sums: &[(f64, f64)], sweeps: usize, tol: f64) -> Result<SolveInfo, SolveError> {
        let (mut rr, mut ff) = (0.0, 0.0);
        for (a, b) in sums {
            rr += a;
            ff += b;
        }
        if !(rr.is_finite() && ff.is_finite()) {
            return Err(SolveError::NonFinite);
        }
        let res = if ff > 0.0 { (rr / ff).sqrt() } else { rr.sqrt() };
        if res > tol {
            return Err(SolveError::Tolerance { residual: res, tol, iterations: sweeps });
        }
        Ok(SolveInfo { iterations: sweeps, residual: Some(res) })
    }

    /// The sweeps of [`Self::solve`] on the compact planes `planes` only (one rank's share): it
    /// reads `f` on those planes and on `sweeps + 1` planes beyond each end (clipped to the
    /// box), writes `x` on `planes` only, and returns the per-plane sums `(‖r‖², ‖f‖²)` of
    /// `planes` in plane order. Every plane is computed as in the whole solve, bitwise.
    pub fn solve_planes(&mut self, data: &mut [f64], alpha: f64, beta: f64, sweeps: usize, planes: Range<usize>) -> Result<Vec<(f64, f64)>, SolveError> {
        check_len(&self.layout, data.len(), "data")?;
        if self.contraction(alpha, beta).is_none() {
            return Err(SolveError::Coefficients { method: "relaxation", needs: "finite alpha > 0, beta >= 0", alpha, beta });
        }
        let geo = &self.geo;
        let r = sweeps + 1;
        let b = beta / (self.layout.h * self.layout.h);
        let d = alpha + 2.0 * geo.nd as f64 * b;
        let coef = Coef { inv_d: 1.0 / d, c: b / d, d, b };
        let threads = rayon::current_num_threads();
        while self.pool.len() < threads {
            self.pool.push(Mutex::new(Scratch::default()));
        }
        // Chunks of at least 8 R planes (≤ 1/8 recomputed at the overlaps), four per thread.
        let mp = geo.planes;
        let (p0, len) = (planes.start, planes.len());
        let n = (len / (8 * r).max(16)).clamp(1, 4 * threads);
        let bounds: Vec<Range<usize>> = (0..n).map(|k| p0 + k * len / n..p0 + (k + 1) * len / n).collect();
        // Copies of the f planes each chunk reads beyond its own planes.
        self.halos.resize_with(n, Vec::new);
        let compact = geo.rows * geo.m0;
        {
            let data = &*data;
            self.halos.par_iter_mut().zip(&bounds).for_each(|(h, z)| {
                let st = Stages::new(geo, z.clone(), r);
                h.clear();
                for v in (st.lo[0]..z.start as i64).chain(z.end as i64..st.hi[0]) {
                    let zr = v.rem_euclid(mp as i64) as usize;
                    for j in 0..geo.rows {
                        let o = geo.data(j, zr);
                        h.extend_from_slice(&data[o..o + geo.m0]);
                    }
                }
                debug_assert_eq!(h.len() % compact, 0);
            });
        }
        // Disjoint mutable regions: chunk k owns data from the start of its first plane.
        let mut regions = Vec::with_capacity(n);
        let mut rest: &mut [f64] = data;
        let mut start = 0;
        for z in bounds.iter().skip(1) {
            let at = geo.data(0, z.start);
            let (a, b) = rest.split_at_mut(at - start);
            regions.push((start, a));
            rest = b;
            start = at;
        }
        regions.push((start, rest));
        let pool = &self.pool;
        let parts: Vec<Vec<(f64, f64)>> = regions
            .into_par_iter()
            .zip(self.halos.par_iter().zip(bounds.par_iter()))
            .map(|((off, region), (halo, z))| {
                with_scratch(pool, |s| run_chunk(geo, coef, sweeps, z.clone(), region, off, halo, s))
            })
            .collect();
        Ok(parts.into_iter().flatten().collect())
    }
}

/// Constants of the sweep.
#[derive(Copy, Clone)]
struct Coef {
    inv_d: f64,
    /// `b/d`.
    c: f64,
    d: f64,
    /// `β/h²`.
    b: f64,
}

fn with_scratch<R>(pool: &[Mutex<Scratch>], f: impl FnOnce(&mut Scratch) -> R) -> R {
    if let Some(slot) = rayon::current_thread_index().and_then(|i| pool.get(i))
        && let Ok(mut s) = slot.try_lock()
    {
        return f(&mut s);
    }
    f(&mut Scratch::default())
}

/// Ring slot of virtual plane `z`.
fn slot(z: i64, n: usize) -> usize {
    z.rem_euclid(n as i64) as usize
}

/// Run the pipeline of one chunk (owned planes `z`); `region` is the data from offset `off`
/// on. Returns per owned plane (Σ r², Σ f²).
// The chunk's geometry, coefficients, data and scratch, as the pipeline reads them; a struct
// would only rename them at the one call site.
#[allow(clippy::too_many_arguments)]
fn run_chunk(
    geo: &Geo,
    coef: Coef,
    sweeps: usize,
    z: Range<usize>,
    region: &mut [f64],
    off: usize,
    halo: &[f64],
    s: &mut Scratch,
) -> Vec<(f64, f64)> {
    let r = sweeps + 1;
    let plen = geo.plen;
    let nf = r + 1;
    s.rings.resize_with(r, Vec::new);
    s.tags.resize(r, [i64::MIN; 3]);
    for (ring, tag) in s.rings.iter_mut().zip(s.tags.iter_mut()) {
        ring.resize(3 * plen, 0.0);
        *tag = [i64::MIN; 3];
    }
    if s.f.len() < nf * plen {
        s.f = vec![0.0; nf * plen];
    }
    for g in &mut s.ghost {
        g.resize(plen, 0.0);
    }
    s.res.resize(plen, 0.0);
    let st = Stages::new(geo, z.clone(), r);
    let mp = geo.planes as i64;
    let (z0, z1) = (z.start as i64, z.end as i64);
    let compact = geo.rows * geo.m0;
    let span = geo.span();
    let ys = if geo.nd == 3 { geo.e0 } else { 0 };
    let mut sums = Vec::with_capacity(z.len());
    for t in st.lo[0]..z1 + r as i64 {
        for stage in 0..=r {
            let zv = t - stage as i64;
            if zv < st.lo[stage] || zv >= st.hi[stage] {
                continue;
            }
            if stage == 0 {
                // Load f (own plane from the data, else from the halo copy) and x₀ = f/d.
                let fp = &mut s.f[slot(zv, nf) * plen..][..plen];
                for j in 0..geo.rows {
                    let src = if (z0..z1).contains(&zv) {
                        let o = geo.data(j, zv as usize) - off;
                        &region[o..o + geo.m0]
                    } else {
                        let k = if zv < z0 { zv - st.lo[0] } else { (z0 - st.lo[0]) + (zv - z1) } as usize;
                        &halo[k * compact + j * geo.m0..][..geo.m0]
                    };
                    fp[geo.row(j)..][..geo.m0].copy_from_slice(src);
                }
                let x0 = &mut s.rings[0][slot(zv, 3) * plen..][..plen];
                for (x, f) in x0.iter_mut().zip(fp.iter()) {
                    *x = f * coef.inv_d;
                }
                geo.fill_ghosts(x0);
                s.tags[0][slot(zv, 3)] = zv;
                continue;
            }
            // Neighbour planes of iterate stage − 1 (ghost planes at the block's ends).
            let (prev, cur) = s.rings.split_at_mut(stage);
            let prev = &prev[stage - 1];
            let tags = s.tags[stage - 1];
            let plane = move |v: i64| {
                debug_assert_eq!(tags[slot(v, 3)], v, "ring of iterate {} lacks plane {v}", stage - 1);
                &prev[slot(v, 3) * plen..][..plen]
            };
            let [g_lo, g_hi] = &mut s.ghost;
            let below: &[f64] = if !geo.periodic && zv == 0 {
                ghost_plane(geo.z[0], &plane, g_lo)
            } else {
                plane(zv - 1)
            };
            let above: &[f64] = if !geo.periodic && zv == mp - 1 {
                ghost_plane(geo.z[1], &plane, g_hi)
            } else {
                plane(zv + 1)
            };
            let x = plane(zv);
            let fp = &s.f[slot(zv, nf) * plen..][..plen];
            if stage < r {
                let out = &mut cur[0][slot(zv, 3) * plen..][..plen];
                sweep(out, fp, x, below, above, coef, span.clone(), ys);
                geo.fill_ghosts(out);
                s.tags[stage][slot(zv, 3)] = zv;
            } else {
                // Residual of x_K, then x_K over f.
                residual(&mut s.res, fp, x, below, above, coef, span.clone(), ys);
                for j in 0..geo.rows {
                    let rw = geo.row(j);
                    s.res[rw - 1] = 0.0;
                    s.res[rw + geo.m0] = 0.0;
                }
                sums.push((sum_sq(&s.res[span.clone()]), sum_sq(&fp[span.clone()])));
                for j in 0..geo.rows {
                    let o = geo.data(j, zv as usize) - off;
                    region[o..o + geo.m0].copy_from_slice(&x[geo.row(j)..][..geo.m0]);
                }
            }
        }
    }
    debug_assert_eq!(sums.len(), z.len());
    sums
}

/// The ghost plane beyond an end of the block: `fac` times the plane the rule names, or zero.
fn ghost_plane<'a>(nb: Nb, plane: &impl Fn(i64) -> &'a [f64], buf: &'a mut Vec<f64>) -> &'a [f64] {
    if nb.fac == 1.0 {
        return plane(nb.idx as i64);
    }
    if nb.fac == 0.0 {
        buf.iter_mut().for_each(|v| *v = 0.0);
    } else {
        for (g, v) in buf.iter_mut().zip(plane(nb.idx as i64)) {
            *g = nb.fac * v;
        }
    }
    buf
}

/// `out = f/d + (b/d) N x` on `span` (the neighbour sum in a fixed order).
#[inline]
// A leaf kernel over slices (the inner loop of the relaxation); its arguments are its operands.
#[allow(clippy::too_many_arguments)]
fn sweep(out: &mut [f64], f: &[f64], x: &[f64], lo: &[f64], hi: &[f64], k: Coef, span: Range<usize>, ys: usize) {
    let (a, b) = (span.start, span.end);
    let out = &mut out[a..b];
    let n = out.len();
    let (f, lo, hi) = (&f[a..b], &lo[a..b], &hi[a..b]);
    let (w, e) = (&x[a - 1..b - 1], &x[a + 1..b + 1]);
    if ys > 0 {
        let (so, no) = (&x[a - ys..b - ys], &x[a + ys..b + ys]);
        for i in 0..n {
            out[i] = f[i] * k.inv_d + k.c * (((w[i] + e[i]) + (so[i] + no[i])) + (lo[i] + hi[i]));
        }
    } else {
        for i in 0..n {
            out[i] = f[i] * k.inv_d + k.c * ((w[i] + e[i]) + (lo[i] + hi[i]));
        }
    }
}

/// `out = f − (d x − b N x)` on `span`.
#[inline]
// A leaf kernel over slices, as `sweep`.
#[allow(clippy::too_many_arguments)]
fn residual(out: &mut [f64], f: &[f64], x: &[f64], lo: &[f64], hi: &[f64], k: Coef, span: Range<usize>, ys: usize) {
    let (a, b) = (span.start, span.end);
    let out = &mut out[a..b];
    let n = out.len();
    let (f, xc, lo, hi) = (&f[a..b], &x[a..b], &lo[a..b], &hi[a..b]);
    let (w, e) = (&x[a - 1..b - 1], &x[a + 1..b + 1]);
    if ys > 0 {
        let (so, no) = (&x[a - ys..b - ys], &x[a + ys..b + ys]);
        for i in 0..n {
            out[i] = f[i] - (k.d * xc[i] - k.b * (((w[i] + e[i]) + (so[i] + no[i])) + (lo[i] + hi[i])));
        }
    } else {
        for i in 0..n {
            out[i] = f[i] - (k.d * xc[i] - k.b * ((w[i] + e[i]) + (lo[i] + hi[i])));
        }
    }
}

/// Σ v² in a fixed order (four interleaved partial sums).
fn sum_sq(v: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let mut it = v.chunks_exact(4);
    for c in &mut it {
        for l in 0..4 {
            acc[l] += c[l] * c[l];
        }
    }
    let tail: f64 = it.remainder().iter().map(|x| x * x).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::TransformSolver;
    use crate::solver::transform::tests::{compact, layout, node_periodic, random_data, rel_err, specs};

    /// Relaxation (tolerance `tol`, planned sweeps) against the transform solve on one layout:
    /// relative 2-norm difference ≤ 3·tol (the error is at most κ = (1+q)/(1−q) times the
    /// relative residual), the reported residual ≤ tol, entries outside `sub` bitwise untouched.
    /// Returns the sweeps used.
    fn check(l: &SolveLayout, beta: f64, tol: f64, seed: u64) -> usize {
        let f = random_data(l, seed);
        let mut x = f.clone();
        let mut s = RelaxSolver::new(l.clone()).unwrap();
        let k = s.sweeps_for(1.0, beta, tol).expect("converges");
        let info = s.solve(&mut x, 1.0, beta, k, tol).unwrap_or_else(|e| panic!("{:?} beta {beta}: {e}", l.axes));
        assert!(info.residual.unwrap() <= tol);
        let mut y = f.clone();
        TransformSolver::new(l.clone()).unwrap().solve(&mut y, 1.0, beta, true).unwrap();
        let err = rel_err(&compact(l, &x), &compact(l, &y));
        assert!(err <= 3.0 * tol, "relaxation vs transform {err:e} for {:?} m {:?} ({k} sweeps)", l.axes, l.sub);
        for i in 0..f.len() {
            let c = [i % l.dims[0], (i / l.dims[0]) % l.dims[1], i / (l.dims[0] * l.dims[1])];
            if !(0..3).all(|a| l.sub[a].contains(&c[a])) {
                assert_eq!(x[i].to_bits(), f[i].to_bits(), "entry {i} outside sub was written");
            }
        }
        k
    }

    /// Law: in 2D, for all 9×9 axis pairs (Dirichlet, Neumann, mixed, periodic; cell-centred
    /// and node unknowns) on a 13×11 block (one chunk) and a 7×150 block (several chunks along
    /// y), with `β/h² = 0.002` (the seed's CN operator, 3 sweeps at 1e-13 tolerance) and
    /// `β/h² = 0.05` (q = 0.17, 14 sweeps), the relaxation solution equals the transform
    /// solution to 3× the tolerance 1e-12, its residual is ≤ 1e-12 and margins are untouched.
    #[test]
    fn relaxation_matches_transform_2d() {
        let specs = specs();
        let h = 0.1;
        let mut seed = 1;
        for m in [[13, 11, 1], [7, 150, 1]] {
            for &sx in &specs {
                for &sy in &specs {
                    for b in [0.002, 0.05] {
                        seed += 1;
                        check(&layout(m, 2, [sx, sy, specs[0]], h), b * h * h, 1e-12, seed);
                    }
                }
            }
        }
        let l = layout([20, 18, 1], 2, [node_periodic(), node_periodic(), specs[0]], h);
        check(&l, 0.05 * h * h, 1e-12, 99);
    }

    /// Law: in 3D, every axis operator on every axis (the other two cycling through the list)
    /// on a 9×7×6 block and a 10×6×120 block (several chunks, the seed's short x), at
    /// `β/h² = 0.002` and 0.02: relaxation = transform to 3× the tolerance 1e-12.
    #[test]
    fn relaxation_matches_transform_3d() {
        let specs = specs();
        let h = 0.1;
        let mut seed = 1000;
        for m in [[9, 7, 6], [10, 6, 120]] {
            for (k, &s) in specs.iter().enumerate() {
                for a in 0..3 {
                    let mut axes = [specs[(k + 1) % 9], specs[(k + 4) % 9], specs[(k + 7) % 9]];
                    axes[a] = s;
                    for b in [0.002, 0.02] {
                        seed += 1;
                        check(&layout(m, 3, axes, h), b * h * h, 1e-12, seed);
                    }
                }
            }
        }
    }

    /// Law: the planned sweeps follow the bound `C q^{K+1} ≤ tol`: 0 for β = 0, none for α = 0
    /// (no contraction); for the seed's S1 viscous operator (3D, `β/h² = 0.00106`, q = 0.0063)
    /// 5 sweeps reach 1e-13 with C = 1; at `β/h² = 0.05` (q = 0.23) 18 sweeps for 1e-12;
    /// 4 sweeps there miss the tolerance and are reported as `Tolerance` with the sweep count.
    #[test]
    fn sweeps_follow_the_bound_and_misses_are_errors() {
        let s = specs();
        let h = 0.1;
        let l = layout([10, 9, 30], 3, [s[4], s[0], s[2]], h);
        let solver = RelaxSolver::new(l.clone()).unwrap();
        assert_eq!(solver.sweeps_for(1.0, 0.0, 1e-13), Some(0));
        assert_eq!(solver.sweeps_for(0.0, 1.0, 1e-13), None);
        let beta = 0.5 * 0.01 * 1e-3 / (0.06858f64 * 0.06858) * h * h;
        assert_eq!(solver.sweeps_for(1.0, beta, 1e-13), Some(5));
        let mut solver = RelaxSolver::new(l.clone()).unwrap();
        let b = 0.05 * h * h;
        assert_eq!(solver.sweeps_for(1.0, b, 1e-12), Some(18));
        let mut x = random_data(&l, 5);
        match solver.solve(&mut x, 1.0, b, 4, 1e-12) {
            Err(SolveError::Tolerance { residual, iterations, .. }) => {
                assert!(residual > 1e-12);
                assert_eq!(iterations, 4);
            }
            other => panic!("expected Tolerance, got {other:?}"),
        }
        let mut x = random_data(&l, 5);
        assert!(matches!(solver.solve(&mut x, 0.0, b, 3, 1e-12), Err(SolveError::Coefficients { method: "relaxation", .. })));
        x[5 + 13 * (5 + 12 * 7)] = f64::NAN;
        assert!(matches!(solver.solve(&mut x, 1.0, b, 3, 1e-12), Err(SolveError::NonFinite)));
    }

    /// Law: the result is bitwise the same in a 1-thread and a 2-thread pool (4 and 8 chunks
    /// with their overlaps), for 2D 150×400 and 3D 10×20×200 blocks with walls, inflow/outflow-
    /// like mixes and a periodic plane axis.
    #[test]
    fn thread_count_independent() {
        let s = specs();
        let h = 0.1;
        let cases = [
            layout([150, 400, 1], 2, [s[4], s[3], s[0]], h),
            layout([10, 20, 200], 3, [s[4], s[0], s[2]], h),
            layout([10, 20, 200], 3, [s[6], s[1], s[8]], h),
        ];
        for (c, l) in cases.iter().enumerate() {
            let f = random_data(l, 40 + c as u64);
            let b = 0.002 * h * h;
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let mut s = RelaxSolver::new(l.clone()).unwrap();
                let k = s.sweeps_for(1.0, b, 1e-13).unwrap();
                let mut x = f.clone();
                let info = pool.install(|| s.solve(&mut x, 1.0, b, k, 1e-13)).unwrap();
                (x, info.residual.unwrap())
            };
            let (a, ra) = run(1);
            let (b2, rb) = run(2);
            assert_eq!(ra.to_bits(), rb.to_bits(), "case {c}: residual");
            assert!(a.iter().zip(&b2).all(|(x, y)| x.to_bits() == y.to_bits()), "case {c}: 1 vs 2 threads");
        }
    }
}
