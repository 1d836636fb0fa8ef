//! The marker surface's per-particle kernels on one sphere of S1's resolution (R = 4.63 h, the
//! seed's fluidized bed, `scenes/seed-fluidization-1204.toml`): drawing the marker footprint, one
//! forcing pass, the constraint residual, spreading the multiplier, and the interior ball
//! footprint (2 samples per axis). A step of S1 does each of these once per sphere (1204 of
//! them), so 1204 × (the sum) / threads is the floor of the marker surface's particle stages.
//!
//! Run with `cargo bench -p dlm-core --bench markers` (one thread: the kernels run one particle
//! per task). The machine is shared: check `uptime` first.

use criterion::{Criterion, criterion_group, criterion_main};
use dlm_core::D3;
use dlm_core::grid::{Boundaries, MacGrid};
use dlm_core::particles::ball_footprint;
use dlm_core::particles::markers::{ball_markers, marker_footprint, marker_footprint_reusing, retraction_at};
use std::hint::black_box;
use std::sync::Arc;

fn bench_markers(c: &mut Criterion) {
    // S1's cell (h = 0.06858) and sphere (d = 0.635), in a closed box of 32 cells.
    let h = 0.06858;
    let radius = 0.3175;
    let n = 32;
    let grid = MacGrid::<D3>::new(&[n, n, n], h, &[0.0, 0.0, 0.0]);
    let bcs = Boundaries::closed();
    let markers: Arc<[_]> = ball_markers::<D3>(radius, h, retraction_at(0.30, 0.45, radius, h)).into();
    let center = [16.37 * h, 15.81 * h, 16.52 * h];
    let u: [Vec<f64>; 3] = std::array::from_fn(|a| (0..grid.num_faces(a)).map(|i| ((i * (a + 3)) as f64 * 0.618_033_988_7).sin()).collect());
    let dv = grid.cell_volume();
    let fp = marker_footprint(&grid, &bcs, center, &markers);
    eprintln!("markers {}, faces {}, entries {}", markers.len(), fp.faces.len(), fp.entries.len());
    let mut spare = Some(fp.clone());
    c.bench_function("marker footprint", |b| {
        b.iter(|| {
            let f = marker_footprint_reusing(&grid, &bcs, black_box(center), &markers, spare.take().unwrap_or_default());
            spare = Some(f);
        })
    });
    let local: Vec<f64> = fp.faces.iter().map(|f| u[f.axis][f.idx]).collect();
    c.bench_function("forcing pass", |b| b.iter(|| fp.passes::<D3>(black_box(local.clone()), 1, dv, |_, _| 0.0)));
    c.bench_function("constraint residual", |b| b.iter(|| fp.residual::<D3>(&fp.faces, black_box(&u), |r, a| r[a] * 0.1)));
    let lam: Vec<f64> = (0..3 * markers.len()).map(|i| (i as f64).cos()).collect();
    c.bench_function("spread", |b| b.iter(|| fp.spread::<D3>(black_box(&lam), dv)));
    c.bench_function("interior ball footprint", |b| b.iter(|| ball_footprint(&grid, &bcs, black_box(center), radius, 2)));
}

criterion_group!(benches, bench_markers);
criterion_main!(benches);
