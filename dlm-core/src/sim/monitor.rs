//! Run monitors: the box-mean fluid velocity and the steady-state test of `time.steady`.

use crate::grid::{Boundaries, MacGrid};
use crate::particles::ParticleSystem;
use dem_collisions::{Angular, Dim};

/// Box-mean fluid velocity (the superficial velocity, solid included), per component:
/// `Σ_f w_f u_f / Π_b n_b` over the faces of each component, where a face on a periodic axis is
/// counted once (face n ≡ face 0 has w = 0) and the two boundary faces of a non-periodic axis
/// carry w = ½ (their control volumes are half cells), all other faces w = 1. This is the
/// trapezoidal rule of ∫u dV / |Ω| along the component's own axis and the midpoint rule across
/// it, exact for fields linear along each axis. Summed in a fixed order (thread-count
/// independent).
pub fn mean_velocity<D: Dim>(grid: &MacGrid<D>, bcs: &Boundaries, u: &[Vec<f64>; 3]) -> [f64; 3] {
    let mut sums = [0.0; 3];
    for a in 0..D::N {
        let mut s = 0.0;
        for (q, v) in u[a].iter().enumerate() {
            s += mean_weight(grid, bcs, a, q) * v;
        }
        sums[a] = s;
    }
    mean_from_sums(grid, sums)
}

/// The weight `w_f` of face `q` (flat index) of component `a` in [`mean_velocity`].
#[inline]
pub fn mean_weight<D: Dim>(grid: &MacGrid<D>, bcs: &Boundaries, a: usize, q: usize) -> f64 {
    let fd = grid.face_dims(a);
    let na = grid.n[a];
    // Faces are stored x-fastest: the index along axis a is (q / stride) % fd[a].
    let stride: usize = fd[..a].iter().product();
    let i = (q / stride) % fd[a];
    if i == 0 || i == na {
        if bcs.is_periodic(a) { if i == 0 { 1.0 } else { 0.0 } } else { 0.5 }
    } else {
        1.0
    }
}

/// [`mean_velocity`] from the weighted sums `Σ_f w_f u_f` per component.
pub fn mean_from_sums<D: Dim>(grid: &MacGrid<D>, sums: [f64; 3]) -> [f64; 3] {
    let cells: f64 = (0..D::N).map(|b| grid.n[b] as f64).product();
    let mut out = [0.0; 3];
    for a in 0..D::N {
        out[a] = sums[a] / cells;
    }
    out
}

/// Consecutive steps the steady test must pass before the run stops.
pub const STEADY_STEPS: usize = 10;

/// The `time.steady` test. After each step it compares the monitored quantities with their
/// values one step earlier: the box-mean velocity Ū, and for the particles their velocities V,
/// angular velocities ω, hydrodynamic forces F and torques T. Each of these five groups passes
/// when `max |Δq| ≤ tol · Δt · scale`. The scales are shared so that a group that is only
/// round-off (Ū in a closed box, the torque on a settling sphere) is measured against the
/// physical size of its kind: velocities against `U* = max(|Ū|, max|V|, u_rms)` (u_rms the box
/// RMS fluid speed), angular velocities against `U*/R` (R the smallest radius), forces against
/// `F* = max(max|F|, max|T|/R, max |ρs − ρf| |P| |g|)` and torques against `F* R`. The run is
/// steady after [`STEADY_STEPS`] consecutive passing steps.
#[derive(Clone, Debug)]
pub struct SteadyMonitor {
    tol: f64,
    prev: Option<Vec<Vec<Vec<f64>>>>,
    passed: usize,
    /// The largest relative rate of the last step, max over groups of max|Δq| / (Δt · scale).
    pub last_rate: f64,
}

/// What the steady test reads after a step.
pub struct SteadyInput<'a, D: Dim> {
    /// Box-mean fluid velocity.
    pub mean: [f64; 3],
    /// Box RMS fluid speed, √(2 KE/|Ω|).
    pub rms: f64,
    /// The particles, if any.
    pub particles: Option<&'a ParticleSystem<D>>,
    /// Fluid density.
    pub fluid_density: f64,
    /// Gravity.
    pub gravity: [f64; 3],
}

impl SteadyMonitor {
    /// A monitor with relative-rate tolerance `tol` (per unit time).
    pub fn new(tol: f64) -> Self {
        Self { tol, prev: None, passed: 0, last_rate: f64::INFINITY }
    }

    /// The tolerance.
    pub fn tolerance(&self) -> f64 {
        self.tol
    }

    /// Feed the state after a step of size `dt`; true once the run is steady.
    pub fn update<D: Dim>(&mut self, input: &SteadyInput<'_, D>, dt: f64) -> bool {
        let norm = |x: &[f64]| x.iter().map(|c| c * c).sum::<f64>().sqrt();
        let mean = input.mean[..D::N].to_vec();
        let mut groups: Vec<Vec<Vec<f64>>> = vec![vec![mean.clone()]];
        let mut u_star = norm(&mean).max(input.rms);
        let mut scales = vec![0.0; 5];
        if let Some(p) = input.particles {
            let v = |x: D::Vector| (0..D::N).map(|a| x[a]).collect::<Vec<f64>>();
            groups.push(p.particles.iter().map(|q| v(q.velocity)).collect());
            groups.push(p.particles.iter().map(|q| q.angular_velocity.components()).collect());
            groups.push(p.particles.iter().map(|q| v(q.force)).collect());
            groups.push(p.particles.iter().map(|q| q.torque.components()).collect());
            let r = p.particles.iter().map(|q| q.radius).fold(f64::INFINITY, f64::min);
            let gmax = |g: &Vec<Vec<f64>>| g.iter().map(|x| norm(x)).fold(0.0, f64::max);
            u_star = u_star.max(gmax(&groups[1]));
            let g = norm(&input.gravity[..D::N]);
            let weight =
                p.particles.iter().map(|q| (q.density - input.fluid_density).abs() * D::ball_volume(q.radius) * g).fold(0.0, f64::max);
            let f_star = gmax(&groups[3]).max(gmax(&groups[4]) / r).max(weight);
            scales = vec![u_star, u_star, u_star / r, f_star, f_star * r];
        } else {
            scales[0] = u_star;
        }
        let mut rate: f64 = 0.0;
        if let Some(prev) = &self.prev {
            for ((g, gp), scale) in groups.iter().zip(prev).zip(&scales) {
                let change =
                    g.iter().zip(gp).map(|(x, y)| norm(&x.iter().zip(y).map(|(a, b)| a - b).collect::<Vec<_>>())).fold(0.0, f64::max);
                let r = if change == 0.0 {
                    0.0
                } else if *scale > 0.0 {
                    change / (dt * scale)
                } else {
                    f64::INFINITY
                };
                rate = rate.max(r);
            }
        } else {
            rate = f64::INFINITY;
        }
        self.prev = Some(groups);
        self.last_rate = rate;
        if rate <= self.tol {
            self.passed += 1;
        } else {
            self.passed = 0;
        }
        self.passed >= STEADY_STEPS
    }

    /// Whether the last [`STEADY_STEPS`] steps passed (the run is steady).
    pub fn reached(&self) -> bool {
        self.passed >= STEADY_STEPS
    }

    /// What the monitor carries from step to step, for a checkpoint.
    pub fn state(&self) -> SteadyState {
        SteadyState { prev: self.prev.clone(), passed: self.passed, last_rate_bits: self.last_rate.to_bits() }
    }

    /// Continue from a checkpoint's [`SteadyState`] (the tolerance stays this monitor's:
    /// `time.steady` may change on resume).
    pub fn restore(&mut self, s: &SteadyState) {
        self.prev = s.prev.clone();
        self.passed = s.passed;
        self.last_rate = f64::from_bits(s.last_rate_bits);
    }
}

/// The steady monitor's state between steps: the quantities of the last step, the count of
/// passing steps and the last rate (as its bits: it is infinite before the second step, which
/// JSON cannot hold). Stored in checkpoints so that a resumed run stops where the uninterrupted
/// one does.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SteadyState {
    /// The monitored groups of the last step.
    pub prev: Option<Vec<Vec<Vec<f64>>>>,
    /// Consecutive passing steps.
    pub passed: usize,
    /// `last_rate` as bits.
    pub last_rate_bits: u64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_collisions::{D2, D3};

    /// The mean of a field linear along every axis is its value at the box centre (the weights
    /// are exact for linear fields), on closed and periodic boxes; on a periodic axis the
    /// duplicate face does not count twice.
    fn mean_of_linear<D: Dim>() {
        let g = MacGrid::<D>::new(&[6, 8, 5], 0.25, &[1.0, -2.0, 0.5]);
        let centre: Vec<f64> = (0..3).map(|b| g.origin[b] + 0.5 * g.length(b)).collect();
        for bcs in [Boundaries::closed(), Boundaries::periodic()] {
            let mut u = [Vec::new(), Vec::new(), Vec::new()];
            for a in 0..D::N {
                let fd = g.face_dims(a);
                u[a] = (0..g.num_faces(a))
                    .map(|i| {
                        let x = g.face_center(a, MacGrid::<D>::unidx(fd, i));
                        let mut v = 1.0 + a as f64;
                        for b in 0..D::N {
                            // Periodic axes get a field constant along them (a linear one is not periodic).
                            if !bcs.is_periodic(b) {
                                v += (0.3 + b as f64) * (x[b] - centre[b]);
                            }
                        }
                        v
                    })
                    .collect();
            }
            let m = mean_velocity(&g, &bcs, &u);
            for a in 0..D::N {
                assert!((m[a] - (1.0 + a as f64)).abs() < 1e-13, "axis {a}: {}", m[a]);
            }
        }
    }
    #[test]
    fn mean_velocity_2d() {
        mean_of_linear::<D2>();
    }
    #[test]
    fn mean_velocity_3d() {
        mean_of_linear::<D3>();
    }

    /// An exponential approach q = 1 − e^{−kt} passes once its rate k e^{−kt}/q drops below the
    /// tolerance, and only after [`STEADY_STEPS`] passing steps; a constant zero state passes.
    #[test]
    fn steady_after_rate_drops() {
        let (k, dt, tol) = (2.0, 0.01, 1e-3);
        let mut m = SteadyMonitor::new(tol);
        let mut stop_t = None;
        for s in 1..5000 {
            let t = s as f64 * dt;
            let q = 1.0 - (-k * t).exp();
            let input = SteadyInput::<D2> { mean: [q, 0.0, 0.0], rms: q, particles: None, fluid_density: 1.0, gravity: [0.0; 3] };
            if m.update(&input, dt) {
                stop_t = Some(t);
                break;
            }
        }
        // Rate k e^{−kt}/(1 − e^{−kt}) = tol at t* = ln(1 + k/tol)/k ≈ 3.80; stops 10 steps later
        // (the backward difference lags by half a step).
        let t_star = (1.0 + k / tol).ln() / k;
        let t = stop_t.expect("never steady");
        assert!((t - t_star - STEADY_STEPS as f64 * dt).abs() < 2.0 * dt, "{t} vs {t_star}");
        let mut z = SteadyMonitor::new(tol);
        let zero = SteadyInput::<D3> { mean: [0.0; 3], rms: 0.0, particles: None, fluid_density: 1.0, gravity: [0.0; 3] };
        let steady: Vec<bool> = (0..STEADY_STEPS + 1).map(|_| z.update(&zero, dt)).collect();
        assert!(!steady[STEADY_STEPS - 1] && steady[STEADY_STEPS]);
    }
}
