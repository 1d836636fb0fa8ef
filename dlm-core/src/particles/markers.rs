//! The marker surface (`particles.boundary = "markers"`): the rigidity constraint imposed at
//! points attached to the particle and carried to the faces by a regularised delta function.
//!
//! # The points
//! Each ball of radius R carries a fixed set of markers on the sphere of radius `R_s = R − r_d h`,
//! attached to its centre (they translate with it; a
//! ball's set is the same in every frame, so rotating it is not needed), spaced about h apart:
//! `⌈2π R_s/h⌉` (rounded up to even) equally spaced on the circle (2D), `⌈4π R_s²/h²⌉` on a Fibonacci spiral (3D),
//! each standing for a shell of thickness h, `ΔV = |∂B(R_s)| h / N`.
//!
//! # The retraction
//! The kernel reaches 1.5 h on both sides of a marker, so a no-slip sphere of markers acts as a
//! body somewhat larger than R_s; the retraction `r_d = a + b h/R` ([`retraction_at`]) puts the
//! body where it belongs. The constant a (0.28 for disks, 0.30 for spheres) is the flat-wall
//! limit of fine grids (Breugem, J. Comput. Phys. 231 (2012), found 0.3 for the same kernel);
//! the curvature term b h/R (b = 0.40, 0.45) is there because on a curved surface the kernel
//! sees more fluid outside the marker than inside. Both are a calibration: the retraction that
//! zeroes the drag error of fixed periodic arrays is linear in h/R (the square cylinder arrays
//! φ = 0.1 and 0.3 at 8–48 cells per diameter, and the simple cubic sphere array φ = 0.064 at
//! 8–16); it is validated on other arrays, Schäfer & Turek's channel and ten Cate's settling
//! sphere (docs/surface-study.md). A constant `particles.retraction` in the scene replaces it.
//!
//! Only the surface carries markers. Markers inside as well (the seed's collocation points fill
//! the particle) were measured to make the body act about a cell larger: the kernel of a surface
//! marker reaches 1.5 h outward, and with the fluid inside held rigid the fluid out to there
//! must be too; with the interior free, the fluid inside the shell balances it.
//!
//! # The kernel
//! The velocity at a marker X, for component a, is interpolated from the faces of component a by
//! the three-point kernel of Roma, Peskin & Berger (J. Comput. Phys. 153 (1999)), a tensor
//! product `δ_h(x) = Π_b φ((x_b − X_b)/h)` with
//!
//! ```text
//! φ(r) = (1 + √(1 − 3r²))/3                 |r| ≤ ½
//! φ(r) = (5 − 3|r| − √(1 − 3(1 − |r|)²))/6   ½ ≤ |r| ≤ 3/2,   0 beyond,
//! ```
//!
//! whose weights sum to one, have zero first moment and a constant sum of squares for every
//! position of X relative to the grid; the same weights spread the marker's force back
//! (`c_lf = W_lf ΔV_l / h^D`). Faces outside the grid or on a Dirichlet box face are left out
//! (there the sums are cut short, and the boundary condition wins: a wall face's own value is the
//! wall's), and a marker whose kernel keeps less than half its weight in the fluid (beyond a
//! wall) is left out.
//!
//! # The constraint on the faces
//! With `I` the interpolation to the markers, `S` the spreading and `R q` the rigid velocity at
//! the markers, one forcing pass changes face f by
//!
//! ```text
//! d_f = Σ_l c_lf μ_l,   μ_l = R_l q − I_l ũ,
//! ```
//!
//! which is linear in ũ and q; the projection (`projection.rs`) builds its response to q, solves
//! the particle's update with the fluid gaining exactly `ρf Σ_f h^D J_fᵀ d_f`, and takes the
//! change of the fluid's momentum inside the ball from the grid (the interior is not forced).
//! The multiplier is kept on the markers, `λ_l ← λ_l + ρf μ_l/Δt`, and spread to the faces at the
//! particle's new position as the next fluid step's forcing: it moves with the particle. At
//! steady state `I u = R q` at the markers, a set that moves with the particle, so the steady
//! state is a smooth function of the particle's position within its cell.
//!
//! Measured (docs/surface-study.md): the drag of a fixed array within 0.5 % of its mean over
//! sub-cell positions at 16 cells per diameter; free particles stable at density ratios 0.5–1.1
//! and in the default scene; the drag error of fixed arrays converging at order 1.5–2 in h from
//! 8 to 32 cells per diameter (larger, and positive, where neighbours are only a few cells
//! apart: the kernels of facing surfaces overlap and the gap acts narrower).

use super::footprint::{FaceWeight, lever_arm, periodic_mirror};
use crate::grid::{Boundaries, MacGrid};
use dem_collisions::Dim;
use std::sync::Arc;

/// One marker: lever arm from the centre, and the volume it stands for.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Marker {
    /// Position relative to the centre.
    pub r: [f64; 3],
    /// Volume ΔV the marker stands for.
    pub dv: f64,
}

/// The three-point regularised delta of Roma, Peskin & Berger (1999), per axis, in cells.
#[inline]
pub fn roma(r: f64) -> f64 {
    let a = r.abs();
    if a <= 0.5 {
        (1.0 + (1.0 - 3.0 * a * a).sqrt()) / 3.0
    } else if a <= 1.5 {
        let b = 1.0 - a;
        (5.0 - 3.0 * a - (1.0 - 3.0 * b * b).max(0.0).sqrt()) / 6.0
    } else {
        0.0
    }
}

/// The marker surface's retraction, in cells, of a ball of radius `radius` on a grid of spacing
/// `h`: `a + b h/R` (module doc; `a` the scene's `particles.retraction`, `b` the curvature term).
#[inline]
pub fn retraction_at(a: f64, b: f64, radius: f64, h: f64) -> f64 {
    a + b * h / radius
}

/// The markers of a ball of radius `radius` on a grid of spacing `h`, on the sphere retracted by
/// `retraction`·h (module doc), in a fixed order.
pub fn ball_markers<D: Dim>(radius: f64, h: f64, retraction: f64) -> Vec<Marker> {
    let rs = (radius - retraction * h).max(0.25 * h);
    let mut out = Vec::new();
    if D::N == 2 {
        // An even count: the set is then mirror-symmetric about both axes (a disk rising on a
        // channel's axis stays on it).
        let n = ((2.0 * std::f64::consts::PI * rs / h).ceil() as usize).max(4).next_multiple_of(2);
        let dv = 2.0 * std::f64::consts::PI * rs * h / n as f64;
        for k in 0..n {
            let t = 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
            out.push(Marker { r: [rs * t.cos(), rs * t.sin(), 0.0], dv });
        }
    } else {
        let area = 4.0 * std::f64::consts::PI * rs * rs;
        let n = ((area / (h * h)).ceil() as usize).max(6);
        let dv = area * h / n as f64;
        // Fibonacci spiral: z equally spaced, longitude stepped by the golden angle.
        let golden = std::f64::consts::PI * (3.0 - 5.0f64.sqrt());
        for k in 0..n {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
            let s = (1.0 - z * z).max(0.0).sqrt();
            let t = golden * k as f64;
            out.push(Marker { r: [rs * s * t.cos(), rs * s * t.sin(), rs * z], dv });
        }
    }
    out
}

/// The marker set of each particle (radius `radii[i]`, retraction a + b h/R): one shared list
/// per distinct radius, in the particles' order.
pub fn marker_sets<D: Dim>(radii: impl Iterator<Item = f64>, h: f64, (a, b): (f64, f64)) -> Vec<Arc<[Marker]>> {
    let mut made: std::collections::HashMap<u64, Arc<[Marker]>> = std::collections::HashMap::new();
    radii.map(|r| Arc::clone(made.entry(r.to_bits()).or_insert_with(|| ball_markers::<D>(r, h, retraction_at(a, b, r, h)).into()))).collect()
}

/// The markers of one particle on the grid: the faces their kernels reach and the weights.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MarkerFootprint {
    /// The faces reached, with `phi` = φ̃_f (Σ of the spread weights) and `r` the face's lever
    /// arm (minimum image), in the order of a scan of the particle's box (axis, then z, y, x).
    pub faces: Vec<FaceWeight>,
    /// r̃_f: the spread-weighted mean lever arm of the markers reaching face f.
    pub arm: Vec<[f64; 3]>,
    /// The markers (lever arm and volume), shared by the particles of one radius.
    pub markers: Arc<[Marker]>,
    /// Row starts of (marker l, component a), row `a·L + l`, into `entries` (length `D·L + 1`).
    pub start: Vec<u32>,
    /// (face index into `faces`, kernel weight W_lf).
    pub entries: Vec<(u32, f64)>,
}

/// Per-axis index range of the particle's box of faces: unwrapped `lo..lo + len`, or the whole
/// period (`full`) when the range would cover it.
#[derive(Copy, Clone, Debug)]
struct AxisRange {
    lo: i64,
    len: usize,
    full: bool,
    m: usize,
    periodic: bool,
}

/// "No slot": the index lies outside the grid.
const NONE: usize = usize::MAX;

/// ⌊x⌋ without a call into libm (x well within the i64 range).
#[inline(always)]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t - ((x < t as f64) as i64)
}

impl AxisRange {
    /// Local slot of unwrapped index i and its grid index; slot [`NONE`] outside the grid.
    #[inline(always)]
    fn slot(&self, i: i64) -> (usize, usize) {
        let g = if self.periodic {
            i.rem_euclid(self.m as i64) as usize
        } else if i < 0 || i >= self.m as i64 {
            return (NONE, 0);
        } else {
            i as usize
        };
        let s = if self.full { g } else { (i - self.lo) as usize };
        (s, g)
    }

    /// The grid index of local slot s (a slot inside the grid).
    #[inline(always)]
    fn grid_index(&self, s: usize) -> usize {
        if self.full {
            s
        } else if self.periodic {
            (self.lo + s as i64).rem_euclid(self.m as i64) as usize
        } else {
            (self.lo + s as i64) as usize
        }
    }
}

/// One marker's kernel along one axis, for the faces normal to it (offset 0) and for the faces of
/// the other components (offset ½): the first index reached and the three weights.
type AxisTaps = [(i64, [f64; 3]); 2];

/// Per-thread work arrays of [`marker_footprint`], kept between calls: a dense slot box per
/// component (accumulated weight and weighted arm, grid index, local number), the list of slots
/// touched, which is all that is reset afterwards, and each marker's kernel taps.
#[derive(Default)]
struct Scratch {
    acc: Vec<(f64, [f64; 3])>,
    gidx: Vec<usize>,
    local: Vec<u32>,
    touched: Vec<u32>,
    taps: Vec<[AxisTaps; 3]>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// The marker footprint of `markers` attached to `center` (module doc).
pub fn marker_footprint<D: Dim>(grid: &MacGrid<D>, bcs: &Boundaries, center: [f64; 3], markers: &Arc<[Marker]>) -> MarkerFootprint {
    marker_footprint_reusing(grid, bcs, center, markers, MarkerFootprint::default())
}

/// [`marker_footprint`], drawn into the lists of `spare` (an earlier footprint, whose contents
/// are dropped): a step draws a footprint of some hundred kB per particle, and reusing the last
/// step's saves the allocator returning and refaulting the pages.
pub fn marker_footprint_reusing<D: Dim>(grid: &MacGrid<D>, bcs: &Boundaries, center: [f64; 3], markers: &Arc<[Marker]>, spare: MarkerFootprint) -> MarkerFootprint {
    SCRATCH.with(|s| marker_footprint_with(&mut s.borrow_mut(), spare, grid, bcs, center, markers))
}

fn marker_footprint_with<D: Dim>(scratch: &mut Scratch, spare: MarkerFootprint, grid: &MacGrid<D>, bcs: &Boundaries, center: [f64; 3], markers: &Arc<[Marker]>) -> MarkerFootprint {
    let h = grid.h;
    let dvc = grid.cell_volume();
    let periodic = [bcs.is_periodic(0), bcs.is_periodic(1), bcs.is_periodic(2)];
    let reach = markers.iter().map(|m| (m.r[0] * m.r[0] + m.r[1] * m.r[1] + m.r[2] * m.r[2]).sqrt()).fold(0.0, f64::max) + 2.0 * h;
    let nm = markers.len();
    let per_marker = 3usize.pow(D::N as u32);
    let MarkerFootprint { mut faces, mut arm, mut start, mut entries, .. } = spare;
    faces.clear();
    arm.clear();
    start.clear();
    entries.clear();
    start.reserve(nm * D::N + 1);
    // Rows component-major: each component's entries are numbered by slot while spread, then
    // renumbered to faces in place.
    entries.reserve(nm * D::N * per_marker);
    let Scratch { acc, gidx, local, touched, taps } = scratch;
    // The kernel taps of every marker, once for all components: along axis b the faces of
    // component b sit at offset 0, those of the others at ½.
    taps.clear();
    taps.extend(markers.iter().map(|mk| {
        let mut t = [[(0i64, [0.0f64; 3]); 2]; 3];
        for b in 0..D::N {
            let x = center[b] + mk.r[b];
            for (k, off) in [0.0, 0.5].into_iter().enumerate() {
                let s = (x - grid.origin[b]) / h - off;
                let i0 = floor_i64(s + 0.5) - 1;
                t[b][k] = (i0, std::array::from_fn(|q| roma(s - (i0 + q as i64) as f64)));
            }
        }
        t
    }));
    for axis in 0..D::N {
        let fd = grid.face_dims(axis);
        let mut rng = [AxisRange { lo: 0, len: 1, full: true, m: 1, periodic: false }; 3];
        for b in 0..D::N {
            let off = if b == axis { 0.0 } else { 0.5 };
            let lo = ((center[b] - reach - grid.origin[b]) / h - off).floor() as i64;
            let hi = ((center[b] + reach - grid.origin[b]) / h - off).ceil() as i64;
            let m = if periodic[b] { grid.n[b] } else { fd[b] };
            let len = (hi - lo + 1) as usize;
            let full = periodic[b] && len >= m;
            rng[b] = AxisRange { lo, len: if full { m } else { len }, full, m, periodic: periodic[b] };
        }
        let (lo_dir, hi_dir) = (bcs.faces[axis][0].is_dirichlet(), bcs.faces[axis][1].is_dirichlet());
        let bx = [rng[0].len, rng[1].len, rng[2].len];
        // Slot → (sum of c, sum of c r) while the kernels are spread; grid index per slot.
        let nslot = bx[0] * bx[1] * bx[2];
        if acc.len() < nslot {
            acc.resize(nslot, (0.0, [0.0; 3]));
            gidx.resize(nslot, usize::MAX);
            local.resize(nslot, u32::MAX);
        }
        let (acc, gidx, local) = (&mut acc[..nslot], &mut gidx[..nslot], &mut local[..nslot]);
        touched.clear();
        let first = entries.len();
        for (mk, tp) in markers.iter().zip(taps.iter()) {
            start.push(entries.len() as u32);
            // Per axis b and kernel tap t: weight, slot along b and grid index (NONE: outside).
            let mut w = [[0.0f64; 3]; 3];
            let mut sl = [[NONE; 3]; 3];
            let mut gi = [[0usize; 3]; 3];
            for b in 0..3 {
                if b >= D::N {
                    w[b] = [1.0, 0.0, 0.0];
                    sl[b][0] = 0;
                    continue;
                }
                let (i0, wb) = tp[b][usize::from(b != axis)];
                w[b] = wb;
                for t in 0..3 {
                    let (sv, g) = rng[b].slot(i0 + t as i64);
                    sl[b][t] = sv;
                    gi[b][t] = g;
                    if b == axis && !periodic[b] && sv != NONE && ((g == 0 && lo_dir) || (g == grid.n[b] && hi_dir)) {
                        sl[b][t] = NONE;
                    }
                }
            }
            let nz = if D::N == 3 { 3 } else { 1 };
            // A marker whose kernel lies more than half outside the fluid (beyond a wall, or
            // pushed into it by an overlap) is left out for this component: the constraint
            // there would ask the few faces left to carry the whole rigid velocity.
            let kept = |b: usize| -> f64 { (0..3).filter(|t| sl[b][*t] != NONE).map(|t| w[b][t]).sum() };
            if kept(0) * kept(1) * kept(2) < 0.5 * (1.0 - 1e-9) {
                continue;
            }
            let cm = mk.dv / dvc;
            let mut row = [(0u32, 0.0f64); 27];
            let mut n = 0;
            for tz in 0..nz {
                let (sz, gz) = (sl[2][tz], gi[2][tz]);
                if sz == NONE {
                    continue;
                }
                for ty in 0..3 {
                    let (sy, gy) = (sl[1][ty], gi[1][ty]);
                    if sy == NONE {
                        continue;
                    }
                    let wyz = w[1][ty] * w[2][tz];
                    for tx in 0..3 {
                        let (sx, gx) = (sl[0][tx], gi[0][tx]);
                        if sx == NONE {
                            continue;
                        }
                        let wt = w[0][tx] * wyz;
                        if wt <= 0.0 {
                            continue;
                        }
                        let slot = (sz * bx[1] + sy) * bx[0] + sx;
                        let c = wt * cm;
                        let a = &mut acc[slot];
                        a.0 += c;
                        for b in 0..D::N {
                            a.1[b] += c * mk.r[b];
                        }
                        if gidx[slot] == usize::MAX {
                            gidx[slot] = MacGrid::<D>::idx(fd, gx, gy, gz);
                            touched.push(slot as u32);
                        }
                        row[n] = (slot as u32, wt);
                        n += 1;
                    }
                }
            }
            entries.extend_from_slice(&row[..n]);
        }
        // Number the touched slots in scan order (a scan of the box when they fill much of it,
        // which also gives each slot's grid position without dividing, else a sort), and leave
        // the work arrays clean.
        let mut add = |slot: usize, c: [usize; 3], faces: &mut Vec<FaceWeight>, arm: &mut Vec<[f64; 3]>| {
            local[slot] = faces.len() as u32;
            let r = lever_arm(grid, &periodic, center, axis, c);
            let mirror = periodic_mirror(grid, &periodic, axis, c);
            let (phi, sr) = acc[slot];
            let mut ra = [0.0; 3];
            for b in 0..D::N {
                ra[b] = sr[b] / phi;
            }
            faces.push(FaceWeight { axis, idx: gidx[slot], mirror, phi, r });
            arm.push(ra);
        };
        if touched.len() * 8 > nslot {
            touched.clear();
            let mut slot = 0;
            for sz in 0..bx[2] {
                let gz = if D::N == 3 { rng[2].grid_index(sz) } else { 0 };
                for sy in 0..bx[1] {
                    let gy = rng[1].grid_index(sy);
                    for sx in 0..bx[0] {
                        if gidx[slot] != usize::MAX {
                            touched.push(slot as u32);
                            add(slot, [rng[0].grid_index(sx), gy, gz], &mut faces, &mut arm);
                        }
                        slot += 1;
                    }
                }
            }
        } else {
            touched.sort_unstable();
            for &slot in touched.iter() {
                let slot = slot as usize;
                add(slot, MacGrid::<D>::unidx(fd, gidx[slot]), &mut faces, &mut arm);
            }
        }
        for e in entries[first..].iter_mut() {
            e.0 = local[e.0 as usize];
        }
        for &slot in touched.iter() {
            let slot = slot as usize;
            acc[slot] = (0.0, [0.0; 3]);
            gidx[slot] = usize::MAX;
            local[slot] = u32::MAX;
        }
    }
    start.push(entries.len() as u32);
    MarkerFootprint { faces, arm, markers: Arc::clone(markers), start, entries }
}

impl MarkerFootprint {
    /// The entries (face index, weight) of marker l, component a.
    pub fn row<D: Dim>(&self, l: usize, a: usize) -> &[(u32, f64)] {
        let k = a * self.markers.len() + l;
        &self.entries[self.start[k] as usize..self.start[k + 1] as usize]
    }

    /// Whether marker l constrains component a (its kernel lies enough in the fluid).
    pub fn is_kept<D: Dim>(&self, l: usize, a: usize) -> bool {
        let k = a * self.markers.len() + l;
        self.start[k] != self.start[k + 1]
    }

    /// `(K ũ)_f` on the faces: interpolate ũ to every marker and spread it back with
    /// `c_lf = W_lf ΔV_l / h^D`.
    pub fn smoothed<D: Dim>(&self, u: &[Vec<f64>; 3], dv_cell: f64) -> Vec<f64> {
        let mut k = vec![0.0; self.faces.len()];
        for (l, m) in self.markers.iter().enumerate() {
            let c = m.dv / dv_cell;
            for a in 0..D::N {
                let row = self.row::<D>(l, a);
                let ui: f64 = row.iter().map(|(f, w)| w * u[a][self.faces[*f as usize].idx]).sum();
                for (f, w) in row {
                    k[*f as usize] += w * c * ui;
                }
            }
        }
        k
    }

    /// `passes` forcing passes on the footprint's faces, starting from the face values `v`
    /// (aligned with [`Self::faces`]) towards the marker targets `target(l, a)`: each pass
    /// interpolates v to every marker, and spreads the mismatch back, `v_f += Σ_l c_lf (target −
    /// I_l v)` (all markers of a pass from the same v, the multi-direct forcing of Luo et al.,
    /// Phys. Rev. E 76 (2007), and Breugem 2012). Returns the total change of v and the
    /// mismatch summed over the passes at each (marker, component), `μ` (the change is `S c μ`).
    pub fn passes<D: Dim>(&self, mut v: Vec<f64>, passes: usize, dv_cell: f64, target: impl Fn(usize, usize) -> f64) -> (Vec<f64>, Vec<f64>) {
        let v0 = v.clone();
        let mut m = vec![0.0; self.markers.len() * D::N];
        let mut mu = vec![0.0; self.markers.len() * D::N];
        for _ in 0..passes {
            for l in 0..self.markers.len() {
                for a in 0..D::N {
                    if !self.is_kept::<D>(l, a) {
                        continue;
                    }
                    let ui: f64 = self.row::<D>(l, a).iter().map(|(f, w)| w * v[*f as usize]).sum();
                    m[l * D::N + a] = target(l, a) - ui;
                    mu[l * D::N + a] += m[l * D::N + a];
                }
            }
            for (l, mk) in self.markers.iter().enumerate() {
                let c = mk.dv / dv_cell;
                for a in 0..D::N {
                    let d = c * m[l * D::N + a];
                    for (f, w) in self.row::<D>(l, a) {
                        v[*f as usize] += w * d;
                    }
                }
            }
        }
        v.iter_mut().zip(&v0).for_each(|(v, v0)| *v -= v0);
        (v, mu)
    }

    /// The face values of marker forces `lam` (per (marker, component), force per volume)
    /// spread to the faces: `Σ_l c_lf λ_l`, aligned with [`Self::faces`].
    pub fn spread<D: Dim>(&self, lam: &[f64], dv_cell: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.faces.len()];
        for (l, mk) in self.markers.iter().enumerate() {
            let c = mk.dv / dv_cell;
            for a in 0..D::N {
                let x = lam[l * D::N + a] * c;
                for (f, w) in self.row::<D>(l, a) {
                    out[*f as usize] += w * x;
                }
            }
        }
        out
    }

    /// The largest |I_l u − (V + ω × r_l)| over markers and components, with `rigid(r, a)` the
    /// rigid velocity component a at lever arm r; `faces` are the footprint's faces (its own
    /// [`Self::faces`], or the same list moved elsewhere).
    pub fn residual<D: Dim>(&self, faces: &[FaceWeight], u: &[Vec<f64>; 3], rigid: impl Fn([f64; 3], usize) -> f64) -> f64 {
        // (The footprint's face values first, in its scan order: the rows then read a short
        // local list instead of the whole field.)
        let local: Vec<f64> = faces.iter().map(|f| u[f.axis][f.idx]).collect();
        let mut res: f64 = 0.0;
        for (l, m) in self.markers.iter().enumerate() {
            for a in 0..D::N {
                let (wsum, ui) = self.row::<D>(l, a).iter().fold((0.0, 0.0), |(s, x), (f, w)| (s + w, x + w * local[*f as usize]));
                if wsum < 0.999 {
                    continue;
                }
                res = res.max((ui - rigid(m.r, a)).abs());
            }
        }
        res
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Boundaries, MacGrid};
    use dem_collisions::{D2, D3};

    #[test]
    fn kernel_moments_hold_at_every_offset() {
        for k in 0..50 {
            let s = k as f64 / 50.0;
            let (mut m0, mut m1, mut m2) = (0.0, 0.0, 0.0);
            for i in -3..=3 {
                let r = s - i as f64;
                let w = roma(r);
                m0 += w;
                m1 += w * r;
                m2 += w * w;
            }
            assert!((m0 - 1.0).abs() < 1e-14, "{s}: Σφ = {m0}");
            assert!(m1.abs() < 1e-14, "{s}: Σ rφ = {m1}");
            assert!((m2 - 0.5).abs() < 1e-14, "{s}: Σφ² = {m2}");
        }
    }

    fn check_moments<D: Dim>(n: usize, radius: f64, center: [f64; 3]) {
        let l = 1.0;
        let h = l / n as f64;
        let grid = MacGrid::<D>::new(&vec![n; D::N], h, &vec![0.0; D::N]);
        let bcs = Boundaries::periodic();
        let mk: Arc<[Marker]> = ball_markers::<D>(radius, h, 0.3).into();
        let fp = marker_footprint(&grid, &bcs, center, &mk);
        let vol: f64 = mk.iter().map(|m| m.dv).sum();
        for a in 0..D::N {
            let s: f64 = fp.faces.iter().filter(|f| f.axis == a).map(|f| f.phi).sum::<f64>() * grid.cell_volume();
            assert!((s - vol).abs() < 1e-9 * vol, "axis {a}: Σ φ̃ h^D = {s}, markers {vol}");
        }
        // The kernel reaches 1.5 h (per axis) around each marker, and no farther.
        for f in &fp.faces {
            let d = (f.r[0] * f.r[0] + f.r[1] * f.r[1] + f.r[2] * f.r[2]).sqrt();
            assert!(d < radius - 0.3 * h + 1.5 * h * (D::N as f64).sqrt() + 1e-12 && d > radius - 0.3 * h - 1.5 * h * (D::N as f64).sqrt() - 1e-12, "face at {d}");
        }
        // The shell markers stand for |∂B(R_s)| h.
        let rs = radius - 0.3 * h;
        let shell = if D::N == 2 { 2.0 * std::f64::consts::PI * rs * h } else { 4.0 * std::f64::consts::PI * rs * rs * h };
        assert!((vol - shell).abs() < 1e-12 * shell, "marker volume {vol} vs {shell}");
    }

    #[test]
    fn spread_weights_conserve_the_marker_volume() {
        check_moments::<D2>(64, 0.125, [0.5013, 0.4871, 0.0]);
        check_moments::<D3>(32, 0.25, [0.5013, 0.4871, 0.5122]);
        // A ball wider than its periodic cell's kernel reach wraps onto itself.
        check_moments::<D3>(16, 0.45, [0.03, 0.97, 0.5]);
    }
}
