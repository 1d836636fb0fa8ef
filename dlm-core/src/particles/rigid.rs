//! Rigid-motion algebra of the constraint: the generalised velocity q = (V, ω) of a particle and
//! the row J_f of the map q ↦ (V + ω × r_f)·e_a that gives the rigid velocity at face f of
//! component a (lever arm r_f from the centre). Shared by the projection, the initial rigid
//! velocity and the correction to the DEM's motion.

use super::footprint::{FaceWeight, Interp};
use dem_collisions::{Angular, Dim};
use nalgebra::{SMatrix, SVector};

/// A 6 × 6 matrix over q (unused rows stay an identity in 2D).
pub(super) type Mat6 = SMatrix<f64, 6, 6>;
/// Generalised coordinates (V, ω), padded to 6 rows.
pub(super) type Vec6 = SVector<f64, 6>;

/// Number of angular components of q: 1 (2D, z) or 3.
pub(super) const fn angular_rows(dim: usize) -> usize {
    if dim == 2 { 1 } else { 3 }
}

/// Generalised coordinates q = (V, ω_active): V in rows 0..D, ω in rows D.. (z only in 2D).
pub(super) fn join<D: Dim>(v: D::Vector, w: D::AngVector) -> Vec6 {
    let mut q = Vec6::zeros();
    for a in 0..D::N {
        q[a] = v[a];
    }
    let w = w.to_xyz();
    if D::N == 2 {
        q[2] = w[2];
    } else {
        q[3] = w[0];
        q[4] = w[1];
        q[5] = w[2];
    }
    q
}

/// Inverse of [`join`].
pub(super) fn split<D: Dim>(q: &Vec6) -> (D::Vector, D::AngVector) {
    let v = D::from_slice(&q.as_slice()[..D::N]);
    let w = if D::N == 2 { [0.0, 0.0, q[2]] } else { [q[3], q[4], q[5]] };
    (v, D::AngVector::from_xyz(w))
}

/// Row J_f of the map q ↦ (V + ω × r_f)·e_a for face f of component a.
pub(super) fn jacobian_row<D: Dim>(f: &FaceWeight) -> Vec6 {
    let mut j = Vec6::zeros();
    let a = f.axis;
    j[a] = 1.0;
    let r = f.r;
    // (e_c × r)_a for c = x, y, z.
    let ec_cross_r = |c: usize| -> f64 {
        let cr = match c {
            0 => [0.0, -r[2], r[1]],
            1 => [r[2], 0.0, -r[0]],
            _ => [-r[1], r[0], 0.0],
        };
        cr[a]
    };
    if D::N == 2 {
        j[2] = ec_cross_r(2);
    } else {
        for c in 0..3 {
            j[3 + c] = ec_cross_r(c);
        }
    }
    j
}

/// Sums of `w J(r)ᵀ J(s)` and `w J(r)ᵀ x` over faces, kept as per-component moments of the lever
/// arms. J(r) is e_a plus a part linear in r, so with W = Σ w, S_r = Σ w r, S_s = Σ w s and
/// S_rs = Σ w r sᵀ per component a the 6 × 6 sum follows at the end ([`Self::matrix`]): 16
/// multiply-adds per face instead of the 36 of a rank-one update of the full matrix.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct JacobianMoments {
    w: [f64; 3],
    sr: [[f64; 3]; 3],
    ss: [[f64; 3]; 3],
    srs: [[[f64; 3]; 3]; 3],
    x: [f64; 3],
    xr: [[f64; 3]; 3],
}

impl JacobianMoments {
    /// Adds `w J(r)ᵀ J(s)` for a face of component `axis`.
    #[inline(always)]
    pub(super) fn add_pair(&mut self, axis: usize, w: f64, r: &[f64; 3], s: &[f64; 3]) {
        self.w[axis] += w;
        for b in 0..3 {
            let wr = w * r[b];
            self.sr[axis][b] += wr;
            self.ss[axis][b] += w * s[b];
            for c in 0..3 {
                self.srs[axis][b][c] += wr * s[c];
            }
        }
    }

    /// Adds `x J(r)ᵀ` (a vector) for a face of component `axis`.
    #[inline(always)]
    pub(super) fn add_vector(&mut self, axis: usize, x: f64, r: &[f64; 3]) {
        self.x[axis] += x;
        for b in 0..3 {
            self.xr[axis][b] += x * r[b];
        }
    }

    /// The columns of the part of J linear in r, per component: `J_a(r) = e_a + L_a r`.
    fn lever<D: Dim>(axis: usize) -> SMatrix<f64, 6, 3> {
        let mut l = SMatrix::<f64, 6, 3>::zeros();
        for b in 0..D::N {
            let mut r = [0.0; 3];
            r[b] = 1.0;
            let mut j = jacobian_row::<D>(&FaceWeight { axis, idx: 0, mirror: usize::MAX, phi: 1.0, r });
            j[axis] -= 1.0;
            l.set_column(b, &j);
        }
        l
    }

    /// `Σ w J(r)ᵀ J(s)` (rows from r, columns from s).
    pub(super) fn matrix<D: Dim>(&self) -> Mat6 {
        let mut m = Mat6::zeros();
        for a in 0..D::N {
            let l = Self::lever::<D>(a);
            let sr = nalgebra::Vector3::from(self.sr[a]);
            let ss = nalgebra::Vector3::from(self.ss[a]);
            let srs = nalgebra::Matrix3::from_fn(|b, c| self.srs[a][b][c]);
            let mut ea = Vec6::zeros();
            ea[a] = 1.0;
            m += ea * ea.transpose() * self.w[a] + ea * (l * ss).transpose() + (l * sr) * ea.transpose() + l * srs * l.transpose();
        }
        m
    }

    /// `Σ x J(r)ᵀ`.
    pub(super) fn vector<D: Dim>(&self) -> Vec6 {
        let mut v = Vec6::zeros();
        for a in 0..D::N {
            let l = Self::lever::<D>(a);
            v[a] += self.x[a];
            v += l * nalgebra::Vector3::from(self.xr[a]);
        }
        v
    }
}

/// The rigid velocity component at face f for generalised velocity q.
#[inline]
pub(super) fn rigid_at<D: Dim>(q: &Vec6, f: &FaceWeight) -> f64 {
    rigid_component::<D>(q, f.axis, &f.r)
}

/// Component `a` of the rigid velocity `V + ω × r` for generalised velocity q (`J(r) q` for a
/// face of component a, without forming the row).
#[inline]
pub(super) fn rigid_component<D: Dim>(q: &Vec6, a: usize, r: &[f64; 3]) -> f64 {
    if D::N == 2 {
        // ω e_z × r = (−ω r_y, ω r_x).
        if a == 0 { q[0] - q[2] * r[1] } else { q[1] + q[2] * r[0] }
    } else {
        let (wx, wy, wz) = (q[3], q[4], q[5]);
        match a {
            0 => q[0] + (wy * r[2] - wz * r[1]),
            1 => q[1] + (wz * r[0] - wx * r[2]),
            _ => q[2] + (wx * r[1] - wy * r[0]),
        }
    }
}

/// An outward neighbour of an interpolated face, as a face of its own (for its lever arm).
pub(super) fn neighbour(f: &FaceWeight, nb: usize, r_nb: [f64; 3]) -> FaceWeight {
    FaceWeight { axis: f.axis, idx: nb, mirror: usize::MAX, phi: 1.0, r: r_nb }
}

/// The velocity the constraint asks of face f for generalised velocity q: the rigid motion, or
/// with an interpolation `U_f + Σ_k c_k (ũ_k − U_k)`.
pub(super) fn target_at<D: Dim>(q: &Vec6, f: &FaceWeight, it: Option<&Interp>, u: &[Vec<f64>; 3]) -> f64 {
    let mut t = rigid_at::<D>(q, f);
    if let Some(it) = it {
        for (c, nb, r_nb) in it.terms() {
            t += c * (u[f.axis][nb] - rigid_at::<D>(q, &neighbour(f, nb, r_nb)));
        }
    }
    t
}
