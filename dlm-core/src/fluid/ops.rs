//! Discrete operators on the MAC grid. Names say where the result lives:
//! `*_to_center` gives a cell-centred array, `*_to_face` the face array of one component.
//!
//! All loops run over rows along x in parallel (rayon); each output entry is computed by one
//! task from its neighbourhood only, so results do not depend on the thread count.

use super::bc::{BcEval, Ghost};
use crate::grid::{FaceBc, MacGrid, Side};
use dem_collisions::Dim;
use rayon::prelude::*;

/// Rows per rayon task so that a task covers at least ~4096 values (3D rows along x can be as
/// short as 10 values; one task per row would be dominated by scheduling).
#[inline]
pub fn rows_per_task(row_len: usize) -> usize {
    (4096 / row_len.max(1)).max(1)
}

/// Range of the unknown (not prescribed) entries of component `comp` along `axis`.
pub fn unknown_range<D: Dim>(bc: &BcEval<D>, comp: usize, axis: usize) -> std::ops::Range<usize> {
    let n = bc.grid.n[axis];
    if axis >= D::N {
        return 0..1;
    }
    if axis != comp {
        return 0..n;
    }
    let r = &bc.rules[comp][axis];
    let lo = if r[0] == Ghost::KnownNode { 1 } else { 0 };
    let hi = match r[1] {
        Ghost::KnownNode | Ghost::PeriodicNode => n,
        _ => n + 1,
    };
    lo..hi
}

/// Divergence of the face velocity, at cell centres: Σₐ (u_a(c+eₐ) − u_a(c))/h.
pub fn divergence_to_center<D: Dim>(grid: &MacGrid<D>, u: &[Vec<f64>; 3], out: &mut [f64]) {
    divergence_rows(grid, u, out, None, 0..grid.n[D::N - 1]);
}

/// [`divergence_to_center`] on the cell planes `planes` of the slowest axis only (one rank's
/// share, `crate::parallel::halo`); the other cells of `out` are left as they are.
pub fn divergence_on_planes<D: Dim>(grid: &MacGrid<D>, u: &[Vec<f64>; 3], out: &mut [f64], planes: std::ops::Range<usize>) {
    divergence_rows(grid, u, out, None, planes);
}

/// The rows (x lines) of the planes `planes` of the slowest axis in an array of extents `dims`.
pub fn plane_rows<D: Dim>(dims: [usize; 3], planes: &std::ops::Range<usize>) -> std::ops::Range<usize> {
    let per = if D::N == 3 { dims[1] } else { 1 };
    planes.start * per..planes.end * per
}

/// [`divergence_to_center`] into `div`, and in the same pass `scaled = factor · div` (the
/// projection's right-hand side).
pub fn divergence_and_scaled<D: Dim>(
    grid: &MacGrid<D>,
    u: &[Vec<f64>; 3],
    div: &mut [f64],
    scaled: &mut [f64],
    factor: f64,
    planes: std::ops::Range<usize>,
) {
    divergence_rows(grid, u, div, Some((scaled, factor)), planes);
}

fn divergence_rows<D: Dim>(
    grid: &MacGrid<D>,
    u: &[Vec<f64>; 3],
    out: &mut [f64],
    scaled: Option<(&mut [f64], f64)>,
    planes: std::ops::Range<usize>,
) {
    let n = grid.n;
    let rows = plane_rows::<D>(n, &planes);
    let vals = rows.start * n[0]..rows.end * n[0];
    let inv_h = 1.0 / grid.h;
    let n0 = n[0];
    // Row of `out`, and the row starts of each component's low and high faces.
    let row_kernel = |row: usize, o: &mut [f64], sc: Option<(&mut [f64], f64)>| {
        let (j, k) = (row % n[1], row / n[1]);
        let empty: &[f64] = &[];
        let mut lo = [empty; 3];
        let mut hi = [empty; 3];
        for a in 0..D::N {
            let d = grid.face_dims(a);
            let f0 = MacGrid::<D>::idx(d, 0, j, k);
            let stride = [1, d[0], d[0] * d[1]][a];
            lo[a] = &u[a][f0..f0 + n0];
            hi[a] = &u[a][f0 + stride..f0 + stride + n0];
        }
        let o = &mut o[..n0];
        for i in 0..n0 {
            let mut s = 0.0;
            for a in 0..D::N {
                s += hi[a][i] - lo[a][i];
            }
            o[i] = s * inv_h;
        }
        if let Some((sc, f)) = sc {
            for (v, d) in sc[..n0].iter_mut().zip(o.iter()) {
                *v = f * d;
            }
        }
    };
    match scaled {
        None => out[vals]
            .par_chunks_mut(n0)
            .enumerate()
            .with_min_len(rows_per_task(n0))
            .for_each(|(row, o)| row_kernel(rows.start + row, o, None)),
        Some((sc, f)) => out[vals.clone()]
            .par_chunks_mut(n0)
            .zip(sc[vals].par_chunks_mut(n0))
            .enumerate()
            .with_min_len(rows_per_task(n0))
            .for_each(|(row, (o, s))| row_kernel(rows.start + row, o, Some((s, f)))),
    }
}

/// Ghost value of a cell-centred pressure-like field beyond face (`axis`, `side`):
/// zero gradient at walls and inflows, zero value at outflows, wrap on periodic axes.
#[inline]
fn cell_ghost<D: Dim>(grid: &MacGrid<D>, bcs: &crate::grid::Boundaries, q: &[f64], mut c: [isize; 3], axis: usize) -> f64 {
    let n = grid.n[axis] as isize;
    let s = if c[axis] < 0 { 0 } else { 1 };
    let inside = if s == 0 { 0 } else { n - 1 };
    match &bcs.faces[axis][s] {
        FaceBc::Periodic => {
            c[axis] = c[axis].rem_euclid(n);
            q[MacGrid::<D>::idx(grid.n, c[0] as usize, c[1] as usize, c[2] as usize)]
        }
        FaceBc::Outflow => {
            c[axis] = inside;
            -q[MacGrid::<D>::idx(grid.n, c[0] as usize, c[1] as usize, c[2] as usize)]
        }
        _ => {
            c[axis] = inside;
            q[MacGrid::<D>::idx(grid.n, c[0] as usize, c[1] as usize, c[2] as usize)]
        }
    }
}

/// Gradient of the cell field `q` along `axis`, on the unknown faces of that component:
/// (q(c) − q(c − e_axis))/h. Prescribed faces are left untouched.
pub fn gradient_at_face<D: Dim>(bc: &BcEval<D>, q: &[f64], axis: usize, fidx: [usize; 3]) -> f64 {
    let grid = &bc.grid;
    let i = fidx[axis];
    let cur = if i < grid.n[axis] {
        q[MacGrid::<D>::idx(grid.n, fidx[0], fidx[1], fidx[2])]
    } else {
        let c = [fidx[0] as isize, fidx[1] as isize, fidx[2] as isize];
        cell_ghost(grid, &bc.bcs, q, c, axis)
    };
    let below = if i > 0 {
        let mut c = fidx;
        c[axis] -= 1;
        q[MacGrid::<D>::idx(grid.n, c[0], c[1], c[2])]
    } else {
        let mut c = [fidx[0] as isize, fidx[1] as isize, fidx[2] as isize];
        c[axis] = -1;
        cell_ghost(grid, &bc.bcs, q, c, axis)
    };
    (cur - below) / grid.h
}

/// Apply `f(flat, [i,j,k], &mut value)` to every unknown entry of component `comp`, in
/// parallel over rows.
pub fn for_unknown_faces<D: Dim>(
    bc: &BcEval<D>,
    comp: usize,
    data: &mut [f64],
    f: impl Fn([usize; 3], &mut f64) + Sync,
) {
    let dims = bc.grid.face_dims(comp);
    let r = [unknown_range(bc, comp, 0), unknown_range(bc, comp, 1), unknown_range(bc, comp, 2)];
    data.par_chunks_mut(dims[0]).enumerate().with_min_len(rows_per_task(dims[0])).for_each(|(row, line)| {
        let (j, k) = (row % dims[1], row / dims[1]);
        if !r[1].contains(&j) || !r[2].contains(&k) {
            return;
        }
        for i in r[0].clone() {
            f([i, j, k], &mut line[i]);
        }
    });
}

/// Advection term ∇·(u ⊗ u) of component `a` at face `fidx`, centred fluxes:
/// along `a` from cell-centre averages squared, across `b ≠ a` from edge averages.
#[inline]
pub fn advection_at_face<D: Dim>(bc: &BcEval<D>, u: &[Vec<f64>; 3], t: f64, a: usize, fidx: [usize; 3]) -> f64 {
    let i = [fidx[0] as isize, fidx[1] as isize, fidx[2] as isize];
    let ua = bc.view(u, a, t);
    let inv_h = 1.0 / bc.grid.h;
    let c = ua.get(i);
    let mut s = 0.0;
    for b in 0..D::N {
        if b == a {
            let up = 0.5 * (ua.get(shifted(i, a, 1)) + c);
            let um = 0.5 * (c + ua.get(shifted(i, a, -1)));
            s += (up * up - um * um) * inv_h;
        } else {
            let ub = bc.view(u, b, t);
            let ua_p = 0.5 * (c + ua.get(shifted(i, b, 1)));
            let ua_m = 0.5 * (ua.get(shifted(i, b, -1)) + c);
            let ip = shifted(i, b, 1);
            let ub_p = 0.5 * (ub.get(ip) + ub.get(shifted(ip, a, -1)));
            let ub_m = 0.5 * (ub.get(i) + ub.get(shifted(i, a, -1)));
            s += (ua_p * ub_p - ua_m * ub_m) * inv_h;
        }
    }
    s
}

/// `p` moved by `d` along `axis`.
#[inline(always)]
fn shifted(mut p: [isize; 3], axis: usize, d: isize) -> [isize; 3] {
    p[axis] += d;
    p
}

/// Laplacian of component `a` at face `fidx` with ghost values at time `t`.
#[inline]
pub fn laplacian_at_face<D: Dim>(bc: &BcEval<D>, u: &[Vec<f64>; 3], t: f64, a: usize, fidx: [usize; 3]) -> f64 {
    let i = [fidx[0] as isize, fidx[1] as isize, fidx[2] as isize];
    let ua = bc.view(u, a, t);
    let c = ua.get(i);
    let mut s = 0.0;
    for b in 0..D::N {
        let mut p = i;
        p[b] += 1;
        let mut m = i;
        m[b] -= 1;
        s += ua.get(p) - 2.0 * c + ua.get(m);
    }
    s / (bc.grid.h * bc.grid.h)
}

/// Velocity interpolated to cell centres (average of the two faces), `D` arrays.
pub fn velocity_to_center<D: Dim>(grid: &MacGrid<D>, u: &[Vec<f64>; 3]) -> Vec<Vec<f64>> {
    (0..D::N)
        .map(|a| {
            let d = grid.face_dims(a);
            let stride = [1, d[0], d[0] * d[1]][a];
            let mut out = vec![0.0; grid.num_cells()];
            let n = grid.n;
            out.par_chunks_mut(n[0]).enumerate().with_min_len(rows_per_task(n[0])).for_each(|(row, o)| {
                let (j, k) = (row % n[1], row / n[1]);
                for i in 0..n[0] {
                    let f = MacGrid::<D>::idx(d, i, j, k);
                    o[i] = 0.5 * (u[a][f] + u[a][f + stride]);
                }
            });
            out
        })
        .collect()
}

/// Vorticity at cell centres from centred differences of the cell-centred velocity (2D: the
/// scalar ω_z; 3D: the three components), one-sided at the box faces.
pub fn vorticity_to_center<D: Dim>(grid: &MacGrid<D>, uc: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = grid.n;
    let d = |comp: usize, axis: usize, c: [usize; 3]| -> f64 {
        let (lo, hi) = (c[axis].saturating_sub(1), (c[axis] + 1).min(n[axis] - 1));
        if hi == lo {
            return 0.0;
        }
        let mut cl = c;
        cl[axis] = lo;
        let mut ch = c;
        ch[axis] = hi;
        (uc[comp][MacGrid::<D>::idx(n, ch[0], ch[1], ch[2])] - uc[comp][MacGrid::<D>::idx(n, cl[0], cl[1], cl[2])])
            / ((hi - lo) as f64 * grid.h)
    };
    let pairs: Vec<(usize, usize)> = if D::N == 2 { vec![(0, 1)] } else { vec![(1, 2), (2, 0), (0, 1)] };
    pairs
        .iter()
        .map(|&(p, q)| {
            // ω = ∂u_q/∂x_p − ∂u_p/∂x_q
            let mut out = vec![0.0; grid.num_cells()];
            out.par_chunks_mut(n[0]).enumerate().with_min_len(rows_per_task(n[0])).for_each(|(row, o)| {
                let (j, k) = (row % n[1], row / n[1]);
                for i in 0..n[0] {
                    o[i] = d(q, p, [i, j, k]) - d(p, q, [i, j, k]);
                }
            });
            out
        })
        .collect()
}

/// Coefficients of the explicit right-hand side of the viscous step (see `NavierStokes::step`).
#[derive(Copy, Clone, Debug)]
pub struct RhsCoefficients {
    /// Time of the known velocity.
    pub t: f64,
    /// Step size.
    pub dt: f64,
    /// Adams–Bashforth weight of Nⁿ.
    pub ab_new: f64,
    /// Adams–Bashforth weight of Nⁿ⁻¹.
    pub ab_old: f64,
    /// νΔt/2.
    pub beta: f64,
    /// Constant body force of this component.
    pub force: f64,
}

/// The explicit right-hand side of component `a`, fused in one pass over its unknown faces:
/// `n_new = N(uⁿ)` and `rhs = uⁿ + Δt(−(ab_new·Nⁿ + ab_old·Nⁿ⁻¹) − ∂p/∂x_a + f) + β Δuⁿ`
/// (`extra(idx)` adds a space-dependent force). Rows whose stencils stay inside the arrays
/// across x run a bounds-check-free row kernel ([`rhs_row`]); for a tangential component
/// (`a ≠ 0`) the two faces next to the x walls read one ghost value of `u_a` each, which is
/// evaluated once per row end. All other faces take the ghost-aware path of
/// [`advection_at_face`] and [`laplacian_at_face`].
// The inputs of one fused pass (state, coefficients, outputs) as the kernel reads them; a
// struct would only rename them at the one call site.
#[allow(clippy::too_many_arguments)]
pub fn explicit_rhs<D: Dim>(
    bc: &BcEval<D>,
    u: &[Vec<f64>; 3],
    p: &[f64],
    n_old: &[f64],
    a: usize,
    k: RhsCoefficients,
    extra: Option<&(dyn Fn([usize; 3]) -> f64 + Sync)>,
    n_new: &mut [f64],
    rhs: &mut [f64],
    planes: std::ops::Range<usize>,
) {
    let g = &bc.grid;
    let da = g.face_dims(a);
    let sa = [1, da[0], da[0] * da[1]];
    let mut db = [[0usize; 3]; 3];
    let mut sb = [[0usize; 3]; 3];
    for b in 0..D::N {
        db[b] = g.face_dims(b);
        sb[b] = [1, db[b][0], db[b][0] * db[b][1]];
    }
    let np = g.n;
    let sp = [1, np[0], np[0] * np[1]];
    let r = [unknown_range(bc, a, 0), unknown_range(bc, a, 1), unknown_range(bc, a, 2)];
    let (inv_h, inv_h2) = (1.0 / g.h, 1.0 / (g.h * g.h));
    let ua = &u[a];
    // Interior: every neighbour the stencils read exists in its array (module doc of `grid`):
    // 1 ≤ idx[a] ≤ n[a] − 1 along a, 1 ≤ idx[b] ≤ n[b] − 2 across.
    let inside = |b: usize, v: usize| v >= 1 && v + if b == a { 1 } else { 2 } <= np[b];
    // The stencils at face `idx` with the two x neighbours of `u_a` given (flat indexing).
    let flat = |idx: [usize; 3], xm: f64, xp: f64| -> (f64, f64) {
        let [i, j, kk] = idx;
        let q = i + da[0] * (j + da[1] * kk);
        let c = ua[q];
        let mut s = 0.0;
        let mut l = 0.0;
        for b in 0..D::N {
            let (up, um) = if b == 0 {
                (xp, xm)
            } else {
                (ua[q + sa[b]], ua[q - sa[b]])
            };
            l += up - 2.0 * c + um;
            if b == a {
                s += 0.25 * ((up + c) * (up + c) - (c + um) * (c + um));
            } else {
                let ub = &u[b];
                let qb = i + db[b][0] * (j + db[b][1] * kk);
                let (sbb, sba) = (sb[b][b], sb[b][a]);
                let flux_p = (c + up) * (ub[qb + sbb] + ub[qb + sbb - sba]);
                let flux_m = (um + c) * (ub[qb] + ub[qb - sba]);
                s += 0.25 * (flux_p - flux_m);
            }
        }
        (s * inv_h, l * inv_h2)
    };
    let finish = |idx: [usize; 3], nval: f64, lap: f64| -> f64 {
        let [i, j, kk] = idx;
        let q = i + da[0] * (j + da[1] * kk);
        let grad = if idx[a] >= 1 && idx[a] < np[a] {
            let qp = i + np[0] * (j + np[1] * kk);
            (p[qp] - p[qp - sp[a]]) * inv_h
        } else {
            gradient_at_face(bc, p, a, idx)
        };
        let f = k.force + extra.map_or(0.0, |e| e(idx));
        ua[q] + k.dt * (-(k.ab_new * nval + k.ab_old * n_old[q]) - grad + f) + k.beta * lap
    };
    let x_rule = bc.rules[a][0];
    let x_wall = [Side::Lo, Side::Hi].map(|side| match bc.bcs.face(0, side) {
        FaceBc::Wall { velocity } if a != 0 => Some(velocity[a]),
        _ => None,
    });
    let ctx = RowCtx {
        u,
        p,
        n_old,
        a,
        da,
        sb,
        sp,
        inv_h,
        inv_h2,
        k,
    };
    let rows = plane_rows::<D>(da, &planes);
    let vals = rows.start * da[0]..rows.end * da[0];
    n_new[vals.clone()]
        .par_chunks_mut(da[0])
        .zip(rhs[vals].par_chunks_mut(da[0]))
        .enumerate()
        .with_min_len(rows_per_task(da[0]))
        .for_each(|(row, (nrow, rrow))| {
            let row = rows.start + row;
            let (j, kk) = (row % da[1], row / da[1]);
            if !r[1].contains(&j) || !r[2].contains(&kk) {
                return;
            }
            let row_inner = (1..D::N).all(|b| inside(b, [0, j, kk][b]));
            // x range of the row kernel: the faces whose x neighbours are in the array.
            let fast = if row_inner && extra.is_none() {
                let lo = r[0].start.max(1);
                let hi = r[0].end.min(if a == 0 { np[0] } else { np[0] - 1 });
                lo..hi.max(lo)
            } else {
                0..0
            };
            if !fast.is_empty() {
                let q0 = fast.start + da[0] * (j + da[1] * kk);
                let qp0 = fast.start + np[0] * (j + np[1] * kk);
                let qb0 = [0, 1, 2].map(|b| {
                    if b < D::N {
                        fast.start + db[b][0] * (j + db[b][1] * kk)
                    } else {
                        0
                    }
                });
                let (nr, rr) = (&mut nrow[fast.clone()], &mut rrow[fast.clone()]);
                match a {
                    0 => rhs_row::<D, 0>(&ctx, q0, qp0, qb0, nr, rr),
                    1 => rhs_row::<D, 1>(&ctx, q0, qp0, qb0, nr, rr),
                    _ => rhs_row::<D, 2>(&ctx, q0, qp0, qb0, nr, rr),
                }
            }
            let view = bc.view(u, a, k.t);
        // Ghost of u_a beyond x side `s` next to the value `inside`: the common cases directly
        // (same operations as `VelocityView::get`), the others through the view.
        let x_ghost = |s: usize, inside: f64, at: [isize; 3]| -> f64 {
            match (x_rule[s], x_wall[s]) {
                (Ghost::DirichletCenter, Some(v)) => 2.0 * v - inside,
                (Ghost::MirrorCenter, _) => inside,
                _ => view.get(at),
            }
        };
            for i in r[0].clone() {
                if fast.contains(&i) {
                    continue;
                }
                let idx = [i, j, kk];
                let q = i + da[0] * (j + da[1] * kk);
                // Tangential component next to an x wall: only u_a(i ± 1) is a ghost.
                let ghost_end = row_inner && a != 0 && (i == 0 || i + 1 == np[0]);
                let (nval, lap) = if ghost_end {
                    let xm = if i == 0 { x_ghost(0, ua[q], [-1, j as isize, kk as isize]) } else { ua[q - 1] };
                    let xp = if i + 1 == np[0] {
                        x_ghost(1, ua[q], [np[0] as isize, j as isize, kk as isize])
                    } else {
                        ua[q + 1]
                    };
                    flat(idx, xm, xp)
                } else if row_inner && (0..D::N).all(|b| inside(b, idx[b])) {
                    flat(idx, ua[q - 1], ua[q + 1])
                } else {
                    (
                        advection_at_face(bc, u, k.t, a, idx),
                        laplacian_at_face(bc, u, k.t, a, idx),
                    )
                };
                nrow[i] = nval;
                rrow[i] = finish(idx, nval, lap);
            }
        });
    let mut r = r;
    let slow = D::N - 1;
    r[slow] = r[slow].start.max(planes.start)..r[slow].end.min(planes.end).max(r[slow].start.max(planes.start));
    outflow_upwind(bc, u, a, k, &r, n_new, rhs);
}

/// Cells next to an outflow face over which the advection is upwinded ([`outflow_upwind`]).
pub const OUTFLOW_UPWIND_CELLS: usize = 3;

/// Whether the fluid leaves through face (`axis`, side `s`): an outflow, or a prescribed velocity
/// pointing out of the box.
fn fluid_leaves(face: &FaceBc, axis: usize, s: usize) -> bool {
    match face {
        FaceBc::Outflow => true,
        FaceBc::Inflow { velocity, .. } => velocity[axis] * if s == 0 { -1.0 } else { 1.0 } > 0.0,
        _ => false,
    }
}

/// Whether face `idx` of component `a` lies in the upwinded layer of [`outflow_upwind`].
pub fn in_outflow_layer<D: Dim>(bc: &BcEval<D>, a: usize, idx: [usize; 3]) -> bool {
    let g = &bc.grid;
    let m = OUTFLOW_UPWIND_CELLS;
    (0..D::N).any(|b| {
        (0..2).any(|s| {
            let last = if b == a { g.n[b] } else { g.n[b] - 1 };
            fluid_leaves(&bc.bcs.faces[b][s], b, s) && if s == 0 { idx[b] < m } else { idx[b] + m > last }
        })
    })
}

/// First-order upwind advection on the faces within [`OUTFLOW_UPWIND_CELLS`] cells of a face the
/// fluid leaves through (an outflow, or a prescribed velocity pointing out of the box), replacing the centred one of [`explicit_rhs`] there (and in `rhs`, through its linear
/// dependence on N). Why: with centred fluxes and the zero-gradient outflow ghosts, the
/// semi-discrete scheme has a growing mode at the outflow once the cell Péclet number U h/ν is
/// large: the tangential velocity alternates in sign from one cell layer to the next, is largest
/// in the last layer, and grows at a rate ~0.4 U/h whatever the time step (measured in a 2D
/// channel with a plug inflow, U h/ν = 33: blow-up at t = 0.46–0.49 for Δt = 1e-3, 5e-4 and
/// 2.5e-4; stable at U h/ν = 10). A prescribed velocity where the fluid leaves (the seed's S1 top
/// face) grows an odd–even wiggle in the last layer the same way (|u| = 660 cm/s at t = 1.53 in
/// S1, 20 cm above the bed). Upwinding the last layers is the usual remedy; it costs first-order
/// accuracy only there, where the flow leaves the box.
fn outflow_upwind<D: Dim>(
    bc: &BcEval<D>,
    u: &[Vec<f64>; 3],
    a: usize,
    k: RhsCoefficients,
    r: &[std::ops::Range<usize>; 3],
    n_new: &mut [f64],
    rhs: &mut [f64],
) {
    let g = &bc.grid;
    let da = g.face_dims(a);
    let m = OUTFLOW_UPWIND_CELLS;
    let leaving: Vec<(usize, usize)> = (0..D::N).flat_map(|b| (0..2).map(move |s| (b, s))).filter(|&(b, s)| fluid_leaves(&bc.bcs.faces[b][s], b, s)).collect();
    if leaving.is_empty() {
        return;
    }
    // Each face once (a face near two leaving faces is in both planes).
    let mut done = std::collections::HashSet::new();
    for (b, s) in leaving {
        // Indices along b of the faces of component a within m cells of that face.
        let last = if b == a { g.n[b] } else { g.n[b] - 1 };
        let along = if s == 0 { 0..m.min(last + 1) } else { last.saturating_sub(m - 1)..last + 1 };
        let mut ranges = r.clone();
        ranges[b] = along.start.max(r[b].start)..along.end.min(r[b].end);
        for kk in ranges[2].clone() {
            for j in ranges[1].clone() {
                for i in ranges[0].clone() {
                    let q = MacGrid::<D>::idx(da, i, j, kk);
                    if !done.insert(q) {
                        continue;
                    }
                    let up = upwind_advection_at_face(bc, u, k.t, a, [i, j, kk]);
                    rhs[q] -= k.dt * k.ab_new * (up - n_new[q]);
                    n_new[q] = up;
                }
            }
        }
    }
}

/// First-order upwind form of [`advection_at_face`]: each flux is the advecting velocity at the
/// flux point times the advected component on its upwind side.
pub fn upwind_advection_at_face<D: Dim>(bc: &BcEval<D>, u: &[Vec<f64>; 3], t: f64, a: usize, fidx: [usize; 3]) -> f64 {
    let i = [fidx[0] as isize, fidx[1] as isize, fidx[2] as isize];
    let ua = bc.view(u, a, t);
    let c = ua.get(i);
    let pick = |vel: f64, lo: f64, hi: f64| if vel > 0.0 { vel * lo } else { vel * hi };
    let mut s = 0.0;
    for b in 0..D::N {
        let (ap, am) = (ua.get(shifted(i, b, 1)), ua.get(shifted(i, b, -1)));
        if b == a {
            let (vp, vm) = (0.5 * (ap + c), 0.5 * (c + am));
            s += pick(vp, c, ap) - pick(vm, am, c);
        } else {
            let ub = bc.view(u, b, t);
            let ip = shifted(i, b, 1);
            let vp = 0.5 * (ub.get(ip) + ub.get(shifted(ip, a, -1)));
            let vm = 0.5 * (ub.get(i) + ub.get(shifted(i, a, -1)));
            s += pick(vp, c, ap) - pick(vm, am, c);
        }
    }
    s / bc.grid.h
}

/// Shared data of [`rhs_row`].
struct RowCtx<'a> {
    u: &'a [Vec<f64>; 3],
    p: &'a [f64],
    n_old: &'a [f64],
    a: usize,
    da: [usize; 3],
    sb: [[usize; 3]; 3],
    sp: [usize; 3],
    inv_h: f64,
    inv_h2: f64,
    k: RhsCoefficients,
}

/// The interior formulas of [`explicit_rhs`] (same operations in the same order) on a row
/// segment starting at flat face index `q0` of component `A` (cell `qp0`, face `qb0[b]` of
/// component `b`), where every neighbour is inside its array: each neighbour row is one
/// slice of the segment's length, so the loop runs without bounds checks.
#[inline(always)]
fn rhs_row<'a, D: Dim, const A: usize>(
    cx: &RowCtx<'a>,
    q0: usize,
    qp0: usize,
    qb0: [usize; 3],
    nrow: &mut [f64],
    rrow: &mut [f64],
) {
    debug_assert_eq!(cx.a, A);
    let len = nrow.len();
    let ua = &cx.u[A][..];
    let sa = [1, cx.da[0], cx.da[0] * cx.da[1]];
    let at = |v: &'a [f64], start: usize| -> &'a [f64] { &v[start..start + len] };
    let c = at(ua, q0);
    let empty: &[f64] = &[];
    let mut up = [empty; 3];
    let mut um = [empty; 3];
    // Cross fluxes: u_b at (+b), (+b −a), (0), (−a).
    let mut bpp = [empty; 3];
    let mut bpm = [empty; 3];
    let mut bmp = [empty; 3];
    let mut bmm = [empty; 3];
    for b in 0..D::N {
        up[b] = at(ua, q0 + sa[b]);
        um[b] = at(ua, q0 - sa[b]);
        if b != A {
            let ub = &cx.u[b][..];
            let (sbb, sba) = (cx.sb[b][b], cx.sb[b][A]);
            bpp[b] = at(ub, qb0[b] + sbb);
            bpm[b] = at(ub, qb0[b] + sbb - sba);
            bmp[b] = at(ub, qb0[b]);
            bmm[b] = at(ub, qb0[b] - sba);
        }
    }
    let pc = at(cx.p, qp0);
    let pm = at(cx.p, qp0 - cx.sp[A]);
    let no = at(cx.n_old, q0);
    let k = cx.k;
    let (inv_h, inv_h2) = (cx.inv_h, cx.inv_h2);
    let f = k.force;
    for t in 0..len {
        let cv = c[t];
        let mut s = 0.0;
        let mut l = 0.0;
        for b in 0..D::N {
            let (u_p, u_m) = (up[b][t], um[b][t]);
            l += u_p - 2.0 * cv + u_m;
            if b == A {
                s += 0.25 * ((u_p + cv) * (u_p + cv) - (cv + u_m) * (cv + u_m));
            } else {
                let flux_p = (cv + u_p) * (bpp[b][t] + bpm[b][t]);
                let flux_m = (u_m + cv) * (bmp[b][t] + bmm[b][t]);
                s += 0.25 * (flux_p - flux_m);
            }
        }
        let nval = s * inv_h;
        let lap = l * inv_h2;
        let grad = (pc[t] - pm[t]) * inv_h;
        nrow[t] = nval;
        rrow[t] = cv + k.dt * (-(k.ab_new * nval + k.ab_old * no[t]) - grad + f) + k.beta * lap;
    }
}


/// `u = u* − Δt ∂φ/∂x_a` on the unknown faces of component `a` (the projection's velocity
/// update); interior faces by direct strides (row slices), faces on the box by
/// [`gradient_at_face`]. Returns max |u| over the written faces and whether they are all
/// finite (both independent of the thread count).
pub fn project_component<D: Dim>(
    bc: &BcEval<D>,
    ustar: &[f64],
    phi: &[f64],
    a: usize,
    dt: f64,
    u: &mut [f64],
    planes: std::ops::Range<usize>,
) -> (f64, bool) {
    let g = &bc.grid;
    let da = g.face_dims(a);
    let np = g.n;
    let sp = [1, np[0], np[0] * np[1]][a];
    let r = [unknown_range(bc, a, 0), unknown_range(bc, a, 1), unknown_range(bc, a, 2)];
    let s = dt / g.h;
    let rows = plane_rows::<D>(da, &planes);
    u[rows.start * da[0]..rows.end * da[0]]
        .par_chunks_mut(da[0])
        .enumerate()
        .with_min_len(rows_per_task(da[0]))
        .map(|(row, line)| {
            let row = rows.start + row;
            let (j, k) = (row % da[1], row / da[1]);
            if !r[1].contains(&j) || !r[2].contains(&k) {
                return (0.0, true);
            }
            let base = da[0] * row;
            let along = [0, j, k][a];
            // Faces whose two cells exist: 1 ≤ idx[a] < n[a].
            let fast = if a == 0 {
                r[0].start.max(1)..r[0].end.min(np[0])
            } else if along >= 1 && along < np[a] {
                r[0].clone()
            } else {
                0..0
            };
            if !fast.is_empty() {
                let len = fast.len();
                let qp = fast.start + np[0] * (j + np[1] * k);
                let (pc, pm) = (&phi[qp..qp + len], &phi[qp - sp..qp - sp + len]);
                let us = &ustar[base + fast.start..base + fast.start + len];
                let out = &mut line[fast.clone()];
                for t in 0..len {
                    out[t] = us[t] - s * (pc[t] - pm[t]);
                }
            }
            for i in r[0].clone() {
                if !fast.contains(&i) {
                    line[i] = ustar[base + i] - dt * gradient_at_face(bc, phi, a, [i, j, k]);
                }
            }
            line[r[0].clone()].iter().fold((0.0f64, true), |(m, f), v| {
                (m.max(v.abs()), f && v.is_finite())
            })
        })
        .reduce(|| (0.0, true), |x, y| (x.0.max(y.0), x.1 && y.1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Boundaries, FaceBc, InflowProfile, MacGrid};
    use dem_collisions::{D2, D3};

    fn boxes() -> Vec<Boundaries> {
        let mut mixed = Boundaries::closed();
        mixed.faces[0] = [FaceBc::Periodic, FaceBc::Periodic];
        mixed.faces[1] = [
            FaceBc::Inflow { velocity: [0.1, 1.0, 0.2], profile: InflowProfile::Parabolic, ramp: Some(0.3) },
            FaceBc::Outflow,
        ];
        let mut lid = Boundaries::closed();
        lid.faces[1][1] = FaceBc::Wall { velocity: [1.0, 0.0, 0.5] };
        vec![Boundaries::periodic(), lid, mixed]
    }

    /// The fused right-hand side equals the ghost-aware per-face formulas on every unknown face
    /// (to round-off, 1e-12), for closed, periodic and inflow/outflow boxes; within
    /// OUTFLOW_UPWIND_CELLS of the outflow the formula is the upwind one.
    fn check<D: Dim>() {
        for bcs in boxes() {
            let grid = MacGrid::<D>::new(&[7, 6, 5], 0.3, &[0.1, -0.2, 0.0]);
            let bc = BcEval::new(&grid, &bcs);
            let mut seed = 7u64;
            let mut rnd = || {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                (seed % 100_000) as f64 / 100_000.0 - 0.5
            };
            let mut u: [Vec<f64>; 3] = Default::default();
            let mut n_old: [Vec<f64>; 3] = Default::default();
            for c in 0..D::N {
                u[c] = (0..grid.num_faces(c)).map(|_| rnd()).collect();
                n_old[c] = (0..grid.num_faces(c)).map(|_| rnd()).collect();
            }
            bc.apply_boundary_nodes(&mut u, 0.4);
            let p: Vec<f64> = (0..grid.num_cells()).map(|_| rnd()).collect();
            let k = RhsCoefficients { t: 0.4, dt: 0.01, ab_new: 1.5, ab_old: -0.5, beta: 0.003, force: 0.7 };
            for c in 0..D::N {
                let mut nn = vec![0.0; grid.num_faces(c)];
                let mut rhs = vec![0.0; grid.num_faces(c)];
                explicit_rhs(&bc, &u, &p, &n_old[c], c, k, None, &mut nn, &mut rhs, 0..grid.face_dims(c)[D::N - 1]);
                let dims = grid.face_dims(c);
                let mut count = 0;
                for_unknown_faces(&bc, c, &mut vec![0.0; grid.num_faces(c)], |_, _| {});
                for q in 0..grid.num_faces(c) {
                    let idx = MacGrid::<D>::unidx(dims, q);
                    if !(0..3).all(|d| unknown_range(&bc, c, d).contains(&idx[d])) {
                        continue;
                    }
                    count += 1;
                    let n_ref = if in_outflow_layer(&bc, c, idx) { upwind_advection_at_face(&bc, &u, k.t, c, idx) } else { advection_at_face(&bc, &u, k.t, c, idx) };
                    let r_ref = u[c][q]
                        + k.dt * (-(k.ab_new * n_ref + k.ab_old * n_old[c][q]) - gradient_at_face(&bc, &p, c, idx) + k.force)
                        + k.beta * laplacian_at_face(&bc, &u, k.t, c, idx);
                    assert!((nn[q] - n_ref).abs() < 1e-12, "N at {idx:?} comp {c}: {} vs {n_ref}", nn[q]);
                    assert!((rhs[q] - r_ref).abs() < 1e-12, "rhs at {idx:?} comp {c}: {} vs {r_ref}", rhs[q]);
                }
                assert!(count > 0);
            }
        }
    }

    #[test]
    fn fused_rhs_matches_ghost_aware_path_2d() {
        check::<D2>();
    }
    #[test]
    fn fused_rhs_matches_ghost_aware_path_3d() {
        check::<D3>();
    }
}
