//! `dlm bench`'s yardstick: the machine's memory bandwidth, measured in the same run, and the
//! bytes one fluid step must move at least, so that the fluid step's time is reported as a
//! ratio to its bytes-moved bound (the ratio, not the seconds, carries from machine to
//! machine; docs/speed.md "Bytes moved").

use rayon::prelude::*;

/// Values per array of the triad: 25 M f64 = 200 MB each, far beyond any cache.
const TRIAD_LEN: usize = 25_000_000;
/// Timed repetitions of the triad (after one untimed); the best is reported.
const TRIAD_REPS: usize = 5;

/// STREAM triad `a = b + s·c` on three 200 MB arrays with the current rayon pool, one chunk per
/// thread (first touch by the same chunking), best of [`TRIAD_REPS`]; bytes/s counted the
/// STREAM way: 24 B per element (two reads, one write, no write-allocate).
pub fn triad_bandwidth() -> f64 {
    let chunk = TRIAD_LEN.div_ceil(rayon::current_num_threads());
    let filled = |v: f64| {
        let mut x = vec![0.0f64; TRIAD_LEN];
        x.par_chunks_mut(chunk).for_each(|c| c.fill(v));
        x
    };
    let (mut a, b, c) = (filled(0.0), filled(1.0), filled(2.0));
    let s = 3.0;
    let mut best = f64::INFINITY;
    for rep in 0..=TRIAD_REPS {
        let t = std::time::Instant::now();
        a.par_chunks_mut(chunk).zip(b.par_chunks(chunk)).zip(c.par_chunks(chunk)).for_each(|((a, b), c)| {
            for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                *a = b + s * c;
            }
        });
        let secs = t.elapsed().as_secs_f64();
        if rep > 0 {
            best = best.min(secs);
        }
    }
    // Keep the result observable (the loop must not be optimised away).
    assert!(a[TRIAD_LEN / 2] == 7.0, "triad result");
    24.0 * TRIAD_LEN as f64 / best
}

/// The bytes a fluid step moves at least, by stage (`advection`, `viscous`, `projection`):
/// every array a pass reads or writes counted once per pass (8 B per value, no
/// write-allocate, caches assumed to hold only the rows a stencil shares).
///
/// With `C` cells, `F_a` faces of component `a`, `F = Σ F_a` and `D` components:
/// * advection (explicit right-hand side, per component: reads all `u_b`, `p`, `Nⁿ⁻¹`, writes
///   `Nⁿ` and the right-hand side): `D·F + D·C + 3F`;
/// * viscous: a transform solve reads and writes its array once per pass (`2·passes·F_a`;
///   `passes` = 3 in 2D or in 3D with an axis of at most 16 unknowns, else 5); relaxation is one
///   pass (`2F`);
/// * projection: divergence and Poisson right-hand side (`F + 2C`), the Poisson solve
///   (`2·passes·C`), the velocity update (`2F + D·C`: reads `u*` and `φ`, writes `u`), the
///   pressure update (`4C`: reads `p`, `φ`, `∇·u*`, writes `p`).
pub fn fluid_bytes(cells: &[usize], relaxation: bool) -> [(&'static str, f64); 3] {
    let d = cells.len();
    let c: usize = cells.iter().product();
    let faces: usize = (0..d).map(|a| c / cells[a] * (cells[a] + 1)).sum();
    let passes = if d == 2 || cells.iter().any(|&n| n <= 16) { 3 } else { 5 };
    let (c, f, d) = (c as f64, faces as f64, d as f64);
    let viscous = if relaxation { 2.0 * f } else { 2.0 * passes as f64 * f };
    let projection = (f + 2.0 * c) + 2.0 * passes as f64 * c + (2.0 * f + d * c) + 4.0 * c;
    [("advection", 8.0 * (d * f + d * c + 3.0 * f)), ("viscous", 8.0 * viscous), ("projection", 8.0 * projection)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Law: the accounting reproduces docs/speed.md's table: 2D 1536 × 2304 ≈ 1.25 GB (12, 12
    /// and 20 arrays of one cell array's size, to the faces' extra row), 3D 10 × 297 × 650 with
    /// the relaxation viscous step 21.6, 6.2 and 24.3 arrays (u_x has 11/10 of the cells' values).
    #[test]
    fn bytes_match_the_table() {
        let total = |b: [(&str, f64); 3]| b.iter().map(|x| x.1).sum::<f64>();
        let cell = 8.0 * 1536.0 * 2304.0;
        let b2 = fluid_bytes(&[1536, 2304], false);
        assert!((b2[0].1 / cell - 12.0).abs() < 0.01 && (b2[1].1 / cell - 12.0).abs() < 0.01);
        assert!((b2[2].1 / cell - 20.0).abs() < 0.01, "{}", b2[2].1 / cell);
        assert!((total(b2) - 1.25e9).abs() < 0.01e9, "{}", total(b2));
        let cell = 8.0 * 10.0 * 297.0 * 650.0;
        let b3 = fluid_bytes(&[10, 297, 650], true);
        assert!(b3[0].1 / cell > 21.5 && b3[0].1 / cell < 21.7, "{}", b3[0].1 / cell);
        assert!(b3[1].1 / cell > 6.1 && b3[1].1 / cell < 6.3, "{}", b3[1].1 / cell);
        assert!(b3[2].1 / cell > 24.2 && b3[2].1 / cell < 24.4, "{}", b3[2].1 / cell);
    }
}
