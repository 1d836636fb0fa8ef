//! Smooth solid fraction of one ball on the velocity faces of the MAC grid.
//!
//! The fraction of face f of axis a is the share of its control volume (the cube of side h
//! centred on the face, `h^D`) covered by the ball, estimated by `s^D` sub-cell samples:
//!
//! ```text
//! φ_f = s^{−D} Σ_k clamp(½ − d_k / (h/s), 0, 1),      d_k = |x_k − G| − R,
//! ```
//!
//! with x_k the centres of the `s^D` sub-cubes of side h/s. Each sample is itself the exact
//! fraction of its sub-cube cut by a plane parallel to a cube face at distance d_k, so φ is a
//! continuous, piecewise smooth function of the particle position (no 0/1 stair-step, no
//! jump when a sample crosses the surface) and converges to the exact fraction as s → ∞;
//! `Σ_f φ_f h^D` is the ball volume to O((h/s)² + h²/R²)
//! relative error. Faces whose centre lies farther than `h√D/2` from the surface are classified
//! without sampling (φ = 0 or 1), so the cost is `O(R^{D−1} h^{1−D} s^D)` samples per ball plus
//! `O((R/h)^D)` distance tests over its bounding box of faces — it never touches the rest of
//! the grid.
//!
//! Periodic axes: distances use the minimum image, and the index range is wrapped (and cut to one
//! period when the ball is wider than the box), so a face is listed at most once per ball. On a
//! periodic axis face `n[a]` of component a duplicates face 0 and is returned as `mirror`.
//! Faces of component a on a Dirichlet box face normal to a (walls, inflow) are never listed:
//! the boundary condition wins over the constraint there.

use crate::grid::{Boundaries, MacGrid};
use dem_collisions::{Dim, minimum_image};

/// One velocity face covered (partly) by a ball.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FaceWeight {
    /// Velocity component (= axis the face is normal to).
    pub axis: usize,
    /// Flat index in the array of that component.
    pub idx: usize,
    /// The duplicate of `idx` on a periodic axis (face `n[a]` ≡ face 0), or `usize::MAX`.
    pub mirror: usize,
    /// Solid fraction φ ∈ (0, 1].
    pub phi: f64,
    /// Lever arm r = x_f − G (minimum image on periodic axes).
    pub r: [f64; 3],
}

/// Default samples per axis: 4^D samples per interface face; with the ramp kernel the volume error
/// of a 16-cells-per-diameter ball is below 1e-4 (see the unit test).
pub const DEFAULT_SAMPLES: usize = 4;

/// The faces covered by the ball `(center, radius)`, in a fixed order (axis, then z, y, x).
pub fn ball_footprint<D: Dim>(
    grid: &MacGrid<D>,
    bcs: &Boundaries,
    center: [f64; 3],
    radius: f64,
    samples: usize,
) -> Vec<FaceWeight> {
    let h = grid.h;
    let s = samples.max(1);
    let hs = h / s as f64;
    let band = h * (D::N as f64).sqrt() * 0.5;
    // About the faces within R + band of the centre, per component.
    let mut out = Vec::with_capacity((D::N as f64 * 1.1 * D::ball_volume((radius + band).max(0.0) / h)) as usize + 16);
    // Sample offsets within the control volume, per axis.
    let offs: Vec<f64> = (0..s).map(|k| ((k as f64 + 0.5) / s as f64 - 0.5) * h).collect();
    let ns = s.pow(D::N as u32);
    let sampler = Sampler::new(radius, hs);
    // Per-axis squared sample offsets (y_b + offs_k)² of the current face, axis-major.
    let mut sq = vec![0.0; 3 * s];
    let periodic = [bcs.is_periodic(0), bcs.is_periodic(1), bcs.is_periodic(2)];
    let lengths = [grid.length(0), grid.length(1), if D::N == 3 { grid.length(2) } else { 1.0 }];
    // Faces farther than this from the centre have φ = 0 (dist ≥ band); used with a margin
    // to skip the far ends of each row of the bounding box.
    let reach = radius + band;
    let (outer, inner) = ((radius + band) * (1.0 + 1e-9), (radius - band) * (1.0 - 1e-9));
    let (face_hi2, face_lo2) = (outer * outer, if inner > 0.0 { inner * inner } else { -1.0 });
    for axis in 0..D::N {
        let fd = grid.face_dims(axis);
        // Index ranges (possibly unwrapped) along each axis.
        let mut ranges: [(i64, i64, usize, bool); 3] = [(0, 0, 1, false); 3];
        for b in 0..3 {
            if b >= D::N {
                ranges[b] = (0, 0, 1, false);
                continue;
            }
            let off = if b == axis { 0.0 } else { 0.5 };
            let x0 = grid.origin[b];
            let lo = ((center[b] - radius - h - x0) / h - off).floor() as i64;
            let hi = ((center[b] + radius + h - x0) / h - off).ceil() as i64;
            // Unique indices along b: a periodic normal axis has n faces (n ≡ 0).
            let m = if periodic[b] { grid.n[b] } else { fd[b] };
            if periodic[b] && (hi - lo + 1) as usize > m {
                ranges[b] = (0, m as i64 - 1, m, true);
            } else {
                ranges[b] = (lo, hi, m, periodic[b]);
            }
        }
        let lo_dirichlet = bcs.faces[axis][0].is_dirichlet();
        let hi_dirichlet = bcs.faces[axis][1].is_dirichlet();
        let off0 = if axis == 0 { 0.0 } else { 0.5 };
        for k in ranges[2].0..=ranges[2].1 {
            let Some(kk) = wrap(k, ranges[2].2, ranges[2].3) else { continue };
            for j in ranges[1].0..=ranges[1].1 {
                let Some(jj) = wrap(j, ranges[1].2, ranges[1].3) else { continue };
                // The x range of this row that can reach the ball: |r_x| < reach² − r_y² − r_z²,
                // widened by a cell on each side (the exact test below decides), or the whole
                // range when the row's offset is not known in closed form (periodic x).
                let (mut i0, mut i1) = (ranges[0].0, ranges[0].1);
                if !periodic[0] {
                    let x = grid.face_center(axis, [0, jj, kk]);
                    let mut t = 0.0;
                    for b in 1..D::N {
                        let mut r = x[b] - center[b];
                        if periodic[b] {
                            r = minimum_image(r, lengths[b]);
                        }
                        t += r * r;
                    }
                    let w2 = reach * reach - t;
                    if w2 < -(reach * reach) * 1e-9 - h * h {
                        continue;
                    }
                    let w = w2.max(0.0).sqrt();
                    let c = (center[0] - grid.origin[0]) / h - off0;
                    i0 = i0.max(((c - w / h).floor() as i64) - 1);
                    i1 = i1.min(((c + w / h).ceil() as i64) + 1);
                }
                for i in i0..=i1 {
                    let Some(ii) = wrap(i, ranges[0].2, ranges[0].3) else { continue };
                    let c = [ii, jj, kk];
                    if !periodic[axis]
                        && ((c[axis] == 0 && lo_dirichlet) || (c[axis] == grid.n[axis] && hi_dirichlet))
                    {
                        continue;
                    }
                    let r = lever_arm(grid, &periodic, center, axis, c);
                    let rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
                    // Faces far outside (inside) the band by the squared distance alone, with a
                    // 1e-9 relative margin: exactly the faces the distance test below would
                    // classify so.
                    let dist = if rr >= face_hi2 {
                        band
                    } else if rr <= face_lo2 {
                        -band
                    } else {
                        rr.sqrt() - radius
                    };
                    let phi = if dist >= band {
                        0.0
                    } else if dist <= -band {
                        1.0
                    } else {
                        for b in 0..D::N {
                            for (q, o) in sq[b * s..(b + 1) * s].iter_mut().zip(&offs) {
                                let y = r[b] + o;
                                *q = y * y;
                            }
                        }
                        sampler.sum::<D>(&sq, s) / ns as f64
                    };
                    if phi <= 0.0 {
                        continue;
                    }
                    let idx = MacGrid::<D>::idx(fd, c[0], c[1], c[2]);
                    let mirror = periodic_mirror(grid, &periodic, axis, c);
                    out.push(FaceWeight { axis, idx, mirror, phi, r });
                }
            }
        }
    }
    out
}

/// The sample sum `Σ_k clamp(½ − (|y_k| − R)/(h/s), 0, 1)` of one face, from the per-axis squares
/// of the sample offsets. Samples are visited in the order of the definition (x fastest) and
/// summed in that order, and a sample whose squared distance lies beyond `hi2` (below `lo2`) is
/// one whose ramp is exactly 0 (1): thresholds with a 1e-9 relative margin, far above rounding,
/// so the sum is bitwise the one of evaluating every sample.
struct Sampler {
    radius: f64,
    hs: f64,
    /// Squared distance from which a sample's ramp is 0.
    hi2: f64,
    /// Squared distance up to which a sample's ramp is 1 (negative: never).
    lo2: f64,
}

impl Sampler {
    fn new(radius: f64, hs: f64) -> Self {
        let outer = (radius + 0.5 * hs) * (1.0 + 1e-9);
        let inner = (radius - 0.5 * hs) * (1.0 - 1e-9);
        Self { radius, hs, hi2: outer * outer, lo2: if inner > 0.0 { inner * inner } else { -1.0 } }
    }

    /// Ramp of one sample at squared distance `rr`.
    #[inline(always)]
    fn ramp(&self, rr: f64) -> f64 {
        let d = rr.sqrt() - self.radius;
        (0.5 - d / self.hs).clamp(0.0, 1.0)
    }

    /// Σ over the s^D samples; `sq` holds s squares per axis (axis-major).
    #[inline]
    fn sum<D: Dim>(&self, sq: &[f64], s: usize) -> f64 {
        let (sx, rest) = sq.split_at(s);
        let (sy, sz) = rest.split_at(s);
        let (xmin, xmax) = sx.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let mut acc = 0.0;
        // rr = ((0 + x²) + y²) [+ z²] exactly as the definition's running sum forms it.
        let row = |acc: &mut f64, base: f64, tail: Option<f64>| {
            // Bounds of the row (fp addition is monotone in each argument).
            let add = |v: f64| match tail {
                Some(z) => v + base + z,
                None => v + base,
            };
            let (lo, hi) = (add(xmin), add(xmax));
            if lo >= self.hi2 {
                return;
            }
            if hi <= self.lo2 {
                for _ in 0..s {
                    *acc += 1.0;
                }
                return;
            }
            if s <= 8 {
                // Every ramp of the row branch-free (vectorisable; a saturated sample gives
                // exactly 0 or 1, as the shortcuts above), then summed in order.
                let mut v = [0.0f64; 8];
                match tail {
                    Some(z) => v.iter_mut().zip(sx).for_each(|(v, &x)| *v = self.ramp(x + base + z)),
                    None => v.iter_mut().zip(sx).for_each(|(v, &x)| *v = self.ramp(x + base)),
                }
                for &v in &v[..s] {
                    *acc += v;
                }
                return;
            }
            for &x in sx {
                let rr = add(x);
                if rr >= self.hi2 {
                    continue;
                }
                *acc += if rr <= self.lo2 { 1.0 } else { self.ramp(rr) };
            }
        };
        if D::N == 2 {
            for &y in sy {
                row(&mut acc, y, None);
            }
        } else {
            for &z in &sz[..s] {
                for &y in sy {
                    row(&mut acc, y, Some(z));
                }
            }
        }
        acc
    }
}

/// A surface face's interpolation for the sharp-interface treatment ([`interpolated_faces`]):
/// the constraint on face f becomes `u_f − U(x_f) = Σ_k c_k (u_k − U(x_k))` over the next one or
/// two faces k of the same component outward along the grid line that points most nearly along
/// the surface normal.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Interp {
    /// Interpolation coefficients (0 for unused entries; both 0 for faces inside the ball).
    pub c: [f64; 2],
    /// Flat indices of the outward neighbours (same component), `usize::MAX` when unused.
    pub nb: [usize; 2],
    /// Lever arms of the neighbours, `r_f + k σ h e_b`.
    pub r_nb: [[f64; 3]; 2],
}

impl Interp {
    /// No interpolation: the face is rigid.
    pub const RIGID: Interp = Interp { c: [0.0; 2], nb: [usize::MAX; 2], r_nb: [[0.0; 3]; 2] };

    /// The used (coefficient, neighbour index, lever arm) terms.
    pub fn terms(&self) -> impl Iterator<Item = (f64, usize, [f64; 3])> + '_ {
        (0..2).filter(|&k| self.c[k] != 0.0).map(|k| (self.c[k], self.nb[k], self.r_nb[k]))
    }
}

/// The faces of the sharp-interface treatment of the ball of radius `radius` (scene key
/// `particles.boundary = "interpolated"`), picked from `raw`, a [`ball_footprint`] of the ball
/// of radius `radius + h` (any sample count): every face whose centre lies in the ball is
/// rigid (weight 1, no interpolation); a face outside whose inward neighbour along the grid axis
/// b of the largest normal component lies inside (the line from the face along −σ e_b,
/// σ = sign r_b, meets the sphere at a distance s < h) is a forcing face, weight 1, with the
/// quadratic through the surface point (relative velocity 0, at −s) and the next two faces
/// outward (at h and 2h), evaluated at the face:
/// `u_f − U_f = 2s/(s + h) (u_1 − U_1) − s/(s + 2h) (u_2 − U_2)` (the direct forcing of
/// Fadlun, Verzicco, Orlandi & Mohd-Yusof, J. Comput. Phys. 161 (2000), along the grid line,
/// one order higher: a linear interpolation leaves the curvature of the profile, −κ s h, in
/// u_f, which shifts the wall outward by O(h) in narrow gaps). When the second neighbour is
/// not in the grid, or back inside the ball, the linear `s/(s + h) (u_1 − U_1)` is used, and a face whose first one is
/// not (a face next to a wall, tangential component) or back inside the ball is rigid. All other faces are dropped.
/// The returned faces keep the order of `raw`; the second list is aligned with them.
pub fn interpolated_faces<D: Dim>(grid: &MacGrid<D>, bcs: &Boundaries, raw: &[FaceWeight], radius: f64) -> (Vec<FaceWeight>, Vec<Interp>) {
    let h = grid.h;
    let r2 = radius * radius;
    let mut faces = Vec::with_capacity(raw.len());
    let mut interp = Vec::with_capacity(raw.len());
    for f in raw {
        let r = f.r;
        let rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
        if rr <= r2 {
            faces.push(FaceWeight { phi: 1.0, ..*f });
            interp.push(Interp::RIGID);
            continue;
        }
        let mut b = 0;
        for a in 1..D::N {
            if r[a].abs() > r[b].abs() {
                b = a;
            }
        }
        let disc = r[b] * r[b] - (rr - r2);
        if disc < 0.0 {
            continue;
        }
        let s = r[b].abs() - disc.sqrt();
        if s >= h {
            continue;
        }
        let sigma = if r[b] >= 0.0 { 1i64 } else { -1 };
        let fd = grid.face_dims(f.axis);
        let c0 = MacGrid::<D>::unidx(fd, f.idx);
        let m = if bcs.is_periodic(b) { grid.n[b] } else { fd[b] };
        // Neighbour k outward: its index and lever arm (minimum image on a periodic axis), or
        // None when it is off the grid or back inside the ball (a gap narrower than the stencil,
        // e.g. between a ball and its own periodic image).
        let step = |k: i64| {
            wrap(c0[b] as i64 + k * sigma, m, bcs.is_periodic(b)).and_then(|i| {
                let mut c = c0;
                c[b] = i;
                let mut rk = r;
                rk[b] += (k * sigma) as f64 * h;
                if bcs.is_periodic(b) {
                    rk[b] = minimum_image(rk[b], grid.length(b));
                }
                let inside = rk[0] * rk[0] + rk[1] * rk[1] + rk[2] * rk[2] <= r2;
                (!inside).then(|| (MacGrid::<D>::idx(fd, c[0], c[1], c[2]), rk))
            })
        };
        let it = match (step(1), step(2)) {
            (Some((n1, r1)), Some((n2, r2))) => Interp { c: [2.0 * s / (s + h), -s / (s + 2.0 * h)], nb: [n1, n2], r_nb: [r1, r2] },
            (Some((n1, r1)), None) => Interp { c: [s / (s + h), 0.0], nb: [n1, usize::MAX], r_nb: [r1, r] },
            _ => Interp::RIGID,
        };
        faces.push(FaceWeight { phi: 1.0, ..*f });
        interp.push(it);
    }
    (faces, interp)
}

/// Lever arm `x_f − G` of face `c` of component `axis` from `center`, the minimum image on the
/// periodic axes.
#[inline]
pub(super) fn lever_arm<D: Dim>(grid: &MacGrid<D>, periodic: &[bool; 3], center: [f64; 3], axis: usize, c: [usize; 3]) -> [f64; 3] {
    let x = grid.face_center(axis, c);
    let mut r = [0.0; 3];
    for b in 0..D::N {
        r[b] = x[b] - center[b];
        if periodic[b] {
            r[b] = minimum_image(r[b], grid.length(b));
        }
    }
    r
}

/// The periodic duplicate of face `c` of component `axis` (face `n[axis]` ≡ face 0 on a periodic
/// normal axis), or `usize::MAX`.
#[inline]
pub(super) fn periodic_mirror<D: Dim>(grid: &MacGrid<D>, periodic: &[bool; 3], axis: usize, c: [usize; 3]) -> usize {
    if periodic[axis] && c[axis] == 0 {
        let mut cm = c;
        cm[axis] = grid.n[axis];
        MacGrid::<D>::idx(grid.face_dims(axis), cm[0], cm[1], cm[2])
    } else {
        usize::MAX
    }
}

/// Map an (unwrapped) index into `0..m`: modulo on periodic axes, `None` outside otherwise.
fn wrap(i: i64, m: usize, periodic: bool) -> Option<usize> {
    if periodic {
        Some(i.rem_euclid(m as i64) as usize)
    } else if i < 0 || i >= m as i64 {
        None
    } else {
        Some(i as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_collisions::{D2, D3};

    /// Σ φ h^D over the faces of each component equals the ball volume (second-order sampling
    /// error; 2e-3 relative at 8 cells per radius is well above the measured ~1e-4), for a
    /// ball off the grid's symmetry points; and a ball straddling a periodic boundary has the
    /// same footprint volume.
    fn check<D: Dim>() {
        let n = [24, 24, 24];
        let h = 0.1;
        let g = MacGrid::<D>::new(&n, h, &[0.0, 0.0, 0.0]);
        let vol = D::ball_volume(0.8);
        for bcs in [Boundaries::closed(), Boundaries::periodic()] {
            for c in [[1.2137, 1.1011, 1.1503], [0.05, 2.31, 0.02]] {
                if !bcs.is_periodic(0) && c[0] < 1.0 {
                    continue;
                }
                let fp = ball_footprint(&g, &bcs, c, 0.8, DEFAULT_SAMPLES);
                for a in 0..D::N {
                    let v: f64 = fp.iter().filter(|f| f.axis == a).map(|f| f.phi).sum::<f64>() * g.cell_volume();
                    assert!((v / vol - 1.0).abs() < 2e-3, "axis {a} {v} vs {vol}");
                }
                // Unique faces.
                let mut keys: Vec<_> = fp.iter().map(|f| (f.axis, f.idx)).collect();
                keys.sort();
                keys.dedup();
                assert_eq!(keys.len(), fp.len());
            }
        }
    }
    /// The definition evaluated directly: every face of the bounding box, every sample, in
    /// the order of the module doc (the form of the first implementation).
    fn direct<D: Dim>(grid: &MacGrid<D>, bcs: &Boundaries, center: [f64; 3], radius: f64, s: usize) -> Vec<FaceWeight> {
        let h = grid.h;
        let hs = h / s as f64;
        let band = h * (D::N as f64).sqrt() * 0.5;
        let offs: Vec<f64> = (0..s).map(|k| ((k as f64 + 0.5) / s as f64 - 0.5) * h).collect();
        let ns = s.pow(D::N as u32);
        let mut out = Vec::new();
        for axis in 0..D::N {
            let fd = grid.face_dims(axis);
            let mut ranges = [(0i64, 0i64, 1usize, false); 3];
            for b in 0..D::N {
                let off = if b == axis { 0.0 } else { 0.5 };
                let lo = ((center[b] - radius - h - grid.origin[b]) / h - off).floor() as i64;
                let hi = ((center[b] + radius + h - grid.origin[b]) / h - off).ceil() as i64;
                let p = bcs.is_periodic(b);
                let m = if p { grid.n[b] } else { fd[b] };
                ranges[b] = if p && (hi - lo + 1) as usize > m { (0, m as i64 - 1, m, true) } else { (lo, hi, m, p) };
            }
            for k in ranges[2].0..=ranges[2].1 {
                let Some(kk) = wrap(k, ranges[2].2, ranges[2].3) else { continue };
                for j in ranges[1].0..=ranges[1].1 {
                    let Some(jj) = wrap(j, ranges[1].2, ranges[1].3) else { continue };
                    for i in ranges[0].0..=ranges[0].1 {
                        let Some(ii) = wrap(i, ranges[0].2, ranges[0].3) else { continue };
                        let c = [ii, jj, kk];
                        if !bcs.is_periodic(axis)
                            && ((c[axis] == 0 && bcs.faces[axis][0].is_dirichlet())
                                || (c[axis] == grid.n[axis] && bcs.faces[axis][1].is_dirichlet()))
                        {
                            continue;
                        }
                        let x = grid.face_center(axis, c);
                        let mut r = [0.0; 3];
                        for b in 0..D::N {
                            r[b] = x[b] - center[b];
                            if bcs.is_periodic(b) {
                                r[b] = minimum_image(r[b], grid.length(b));
                            }
                        }
                        let dist = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt() - radius;
                        let phi = if dist >= band {
                            0.0
                        } else if dist <= -band {
                            1.0
                        } else {
                            let mut acc = 0.0;
                            for q in 0..ns {
                                let (mut rr, mut qq) = (0.0, q);
                                for b in 0..D::N {
                                    let y = r[b] + offs[qq % s];
                                    qq /= s;
                                    rr += y * y;
                                }
                                acc += (0.5 - (rr.sqrt() - radius) / hs).clamp(0.0, 1.0);
                            }
                            acc / ns as f64
                        };
                        if phi <= 0.0 {
                            continue;
                        }
                        let idx = MacGrid::<D>::idx(fd, c[0], c[1], c[2]);
                        let mirror = if bcs.is_periodic(axis) && c[axis] == 0 {
                            let mut cm = c;
                            cm[axis] = grid.n[axis];
                            MacGrid::<D>::idx(fd, cm[0], cm[1], cm[2])
                        } else {
                            usize::MAX
                        };
                        out.push(FaceWeight { axis, idx, mirror, phi, r });
                    }
                }
            }
        }
        out
    }

    /// The pruned, row-wise evaluation is bitwise the direct one: balls of several radii (from
    /// under one sample to many cells) at pseudo-random positions, near walls and across
    /// periodic boundaries, for 1 to 5 samples per axis, with walls, periodic and mixed boxes.
    fn bitwise_direct<D: Dim>() {
        let n = [13, 11, 12];
        let h = 0.1;
        let g = MacGrid::<D>::new(&n, h, &[-0.3, 0.2, 0.05]);
        let mut mixed = Boundaries::closed();
        mixed.faces[1] = Boundaries::periodic().faces[1].clone();
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut faces = 0;
        for bcs in [Boundaries::closed(), Boundaries::periodic(), mixed] {
            for s in 1..=5 {
                for _ in 0..12 {
                    let radius = [0.01, 0.07, 0.23, 0.41, 0.66][(rnd() * 5.0) as usize];
                    let mut c = [0.0; 3];
                    for b in 0..D::N {
                        c[b] = g.origin[b] + rnd() * g.length(b);
                    }
                    let fast = ball_footprint(&g, &bcs, c, radius, s);
                    let slow = direct(&g, &bcs, c, radius, s);
                    assert_eq!(fast.len(), slow.len(), "s {s} c {c:?} R {radius}");
                    for (a, b) in fast.iter().zip(&slow) {
                        assert_eq!((a.axis, a.idx, a.mirror), (b.axis, b.idx, b.mirror));
                        assert_eq!(a.phi.to_bits(), b.phi.to_bits(), "s {s} c {c:?} R {radius}: {} vs {}", a.phi, b.phi);
                        assert_eq!(a.r.map(f64::to_bits), b.r.map(f64::to_bits));
                    }
                    faces += fast.len();
                }
            }
        }
        assert!(faces > 1000, "{faces}");
    }
    #[test]
    fn bitwise_direct_2d() {
        bitwise_direct::<D2>();
    }
    #[test]
    fn bitwise_direct_3d() {
        bitwise_direct::<D3>();
    }
    #[test]
    fn footprint_volume_2d() {
        check::<D2>();
    }
    #[test]
    fn footprint_volume_3d() {
        check::<D3>();
    }

    /// The sharp-interface stencil: every face inside the ball is rigid; every forcing face lies
    /// outside within one cell of the surface along its grid line, with coefficients
    /// 2s/(s + h) ∈ [0, 1) and −s/(s + 2h) ∈ (−⅓, 0] whose neighbours lie outward on that
    /// line (h and 2h away); and the quadratic is exact: a field that is, along each forcing
    /// face's line, a quadratic in the distance from the surface point, vanishing there,
    /// satisfies every constraint.
    fn interpolated<D: Dim>() {
        let g = MacGrid::<D>::new(&[24, 24, 24], 0.1, &[0.0; 3]);
        let bcs = Boundaries::closed();
        let (c, radius) = ([1.2137, 1.1011, 1.1503], 0.6);
        let raw = ball_footprint(&g, &bcs, c, radius + g.h, 1);
        let (faces, interp) = interpolated_faces(&g, &bcs, &raw, radius);
        assert_eq!(faces.len(), interp.len());
        let inside = raw.iter().filter(|f| f.r.iter().map(|x| x * x).sum::<f64>() <= radius * radius).count();
        assert_eq!(faces.iter().zip(&interp).filter(|(_, it)| it.terms().count() == 0).count(), inside);
        let mut forcing = 0;
        for (f, it) in faces.iter().zip(&interp) {
            assert_eq!(f.phi, 1.0);
            let rr = f.r.iter().map(|x| x * x).sum::<f64>().sqrt();
            if rr <= radius {
                continue;
            }
            forcing += 1;
            assert!(rr - radius < g.h, "{rr}");
            let [c1, c2] = it.c;
            assert!((0.0..1.0).contains(&c1) && c2 > -1.0 / 3.0 && c2 <= 0.0, "{c1} {c2}");
            // The line: the axis b along which r_nb differs from r, direction σ.
            let b = (0..D::N).find(|&b| it.r_nb[0][b] != f.r[b]).unwrap();
            let sigma = (it.r_nb[0][b] - f.r[b]).signum();
            assert!((it.r_nb[0][b] - f.r[b] - sigma * g.h).abs() < 1e-12 && (it.r_nb[1][b] - f.r[b] - 2.0 * sigma * g.h).abs() < 1e-12);
            // Distance from the face back to the surface along −σ e_b (s), and a quadratic in
            // t + s, t the coordinate along σ e_b from the face.
            let s = g.h * c1 / (2.0 - c1);
            let q = |t: f64| 0.7 * (t + s) - 3.1 * (t + s) * (t + s);
            let value = c1 * q(g.h) + c2 * q(2.0 * g.h);
            assert!((value - q(0.0)).abs() < 1e-12, "{value} vs {}", q(0.0));
            // s is the distance to the sphere along the line.
            let mut x = f.r;
            x[b] -= sigma * s;
            assert!((x.iter().map(|v| v * v).sum::<f64>().sqrt() - radius).abs() < 1e-9);
        }
        assert!(forcing > 20, "{forcing}");
    }
    #[test]
    fn interpolated_stencil_2d() {
        interpolated::<D2>();
    }
    #[test]
    fn interpolated_stencil_3d() {
        interpolated::<D3>();
    }
}
