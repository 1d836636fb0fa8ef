//! ParaView frames of a run: cell-centred velocity, pressure and vorticity as a `.pvd` series
//! (adapters::vtk), written at the scene's `output.frames` interval (multiples of it) and at its
//! `output.frame_times`.

use adapters::vtk::SeriesWriter;
use adapters::CellField;
use dlm_core::Dim;
use dlm_core::fluid::ops::{velocity_to_center, vorticity_to_center};
use dlm_core::scene::FrameFormat;
use dlm_core::sim::{ObserverError, Simulation};
use std::path::Path;

/// Writes a frame whenever the simulated time passes the next frame time.
pub struct FrameWriter {
    out: std::path::PathBuf,
    resume: bool,
    series: Option<SeriesWriter>,
    particles: Option<SeriesWriter>,
    foam: Option<adapters::foam::FoamCase>,
    interval: Option<f64>,
    next: f64,
    times: Vec<f64>,
    next_time: usize,
    format: FrameFormat,
    /// Time of the last frame written.
    last: Option<f64>,
    /// Whether this process writes the frames (rank 0). The others take part in gathering the
    /// fields of each frame when the stencils are split among ranks, and write nothing.
    writes: bool,
    /// Whether the first call (the start of the run) was observed.
    started: bool,
}

impl FrameWriter {
    /// A writer into `out/vtk`, or `None` when the scene asks for no frames. With `resume`, the
    /// existing series is kept up to the restart time (the first observed time), a frame at that
    /// time included, and continued.
    pub fn new<D: Dim>(sim: &Simulation<D>, out: &Path, resume: bool, writes: bool) -> Option<Self> {
        let (interval, times) = (sim.params.frame_interval, sim.params.frame_times.clone());
        if interval.is_none() && times.is_empty() {
            return None;
        }
        Some(Self { out: out.join("vtk"), resume, series: None, particles: None, foam: None, interval, next: f64::INFINITY, times, next_time: 0, format: sim.params.frame_format, last: None, writes, started: false })
    }

    /// Write a frame if one is due.
    pub fn observe<D: Dim>(&mut self, sim: &Simulation<D>) -> Result<(), ObserverError> {
        let t = sim.fluid.time;
        if !self.started {
            self.started = true;
            // First call: the (possibly restored) start of the run.
            // On resume the series keeps its frames up to the restart time, that time's own
            // included: it was written before the checkpoint (the observer runs first), and with
            // an adaptive step it sits past a multiple of the interval, where it would not be
            // written again.
            let tol = 1e-9 * t.abs().max(1.0);
            let open = |name: &str| if self.resume { SeriesWriter::resume(&self.out, name, t + tol) } else { SeriesWriter::new(&self.out, name) };
            // A rank that does not write keeps only the frame times.
            if self.writes {
                self.series = Some(open("fluid")?);
            }
            if sim.particles.is_some() && self.writes {
                self.particles = Some(open("particles")?);
            }
            if let Some(fc) = sim.params.foam_output.as_ref().filter(|_| self.writes) {
                use adapters::foam::{FoamCase, FoamCaseOptions, PatchKind};
                let mut patches = [PatchKind::Wall; 6];
                for a in 0..D::N {
                    for side in 0..2 {
                        patches[2 * a + side] = match sim.params.boundaries.faces[a][side] {
                            dlm_core::grid::FaceBc::Wall { .. } => PatchKind::Wall,
                            _ => PatchKind::Patch,
                        };
                    }
                }
                let opts = FoamCaseOptions { coarsen: fc.coarsen.unwrap_or(1), patches, kinematic_pressure: true, ..Default::default() };
                self.foam = Some(FoamCase::create(self.out.with_file_name("foam"), &sim.fluid.grid, opts)?);
            }
            // Frame times are multiples of the interval (so a resumed series continues the
            // uninterrupted one's) and the listed times not yet passed.
            if let Some(i) = self.interval {
                self.next = ((t - tol) / i).ceil().max(0.0) * i;
            }
            self.next_time = self.times.iter().take_while(|&&x| x < t - tol).count();
            let written = self.series.as_ref().and_then(|w| w.entries().last()).is_some_and(|e| (e.time - t).abs() <= tol);
            if written {
                if let Some(i) = self.interval {
                    while self.next <= t + tol {
                        self.next += i;
                    }
                }
                self.next_time = self.times.iter().take_while(|&&x| x <= t + tol).count();
                self.last = Some(t);
                return Ok(());
            }
        }
        let tol = 1e-9 * t.abs().max(1.0);
        let listed = self.times.get(self.next_time).is_some_and(|&x| t >= x - tol);
        if t < self.next - tol && !listed {
            return Ok(());
        }
        if let Some(i) = self.interval {
            while self.next <= t + tol {
                self.next += i;
            }
        }
        while self.times.get(self.next_time).is_some_and(|&x| x <= t + tol) {
            self.next_time += 1;
        }
        self.write(sim, t)
    }

    /// After a run stopped early because it was steady (`time.steady`): the final state as a
    /// frame (unless one was written at its time), and, for each `frame_times` entry after the
    /// stop, the final (steady) state labelled with that time.
    pub fn finish<D: Dim>(&mut self, sim: &Simulation<D>) -> Result<(), ObserverError> {
        let t = sim.fluid.time;
        if !self.started {
            self.observe(sim)?;
        }
        if self.last != Some(t) {
            self.write(sim, t)?;
        }
        let tol = 1e-9 * t.abs().max(1.0);
        let later: Vec<f64> = self.times[self.next_time..].iter().copied().filter(|&x| x > t + tol).collect();
        if !later.is_empty() {
            eprintln!("steady at t = {t:.6}: frame_times {later:?} written with the final (steady) state");
        }
        for x in later {
            self.write(sim, x)?;
        }
        self.next_time = self.times.len();
        Ok(())
    }

    /// One frame of the current state, labelled with time `t`.
    fn write<D: Dim>(&mut self, sim: &Simulation<D>, t: f64) -> Result<(), ObserverError> {
        self.last = Some(t);
        // Collective when the stencils are split: every rank gathers, rank 0 writes.
        let (u, p) = sim.fluid.whole_fields();
        if !self.writes {
            return Ok(());
        }
        let grid = &sim.fluid.grid;
        let uc = velocity_to_center(grid, &u);
        let w = vorticity_to_center(grid, &uc);
        let mut fields = vec![if D::N == 2 {
            CellField::vector2("velocity", [&uc[0], &uc[1]])
        } else {
            CellField::vector3("velocity", [&uc[0], &uc[1], &uc[2]])
        }];
        fields.push(CellField::scalar("pressure", &p));
        fields.push(if D::N == 2 {
            CellField::scalar("vorticity", &w[0])
        } else {
            CellField::vector3("vorticity", [&w[0], &w[1], &w[2]])
        });
        let alpha = sim.particles.as_ref().map(|p| p.solid_fraction(grid, &sim.params.boundaries));
        if let Some(a) = &alpha {
            fields.push(CellField::scalar("solid_fraction", a));
        }
        let series = self.series.as_mut().expect("opened above");
        match self.format {
            FrameFormat::Vti => series.write_fields(t, grid, &fields)?,
            FrameFormat::Vtu => series.write_fields_vtu(t, grid, &fields)?,
        };
        let frame = sim.particles.as_ref().map(particle_frame);
        if let (Some(w), Some(frame)) = (self.particles.as_mut(), frame.as_ref()) {
            match self.format {
                FrameFormat::Vti => w.write_particles(t, frame)?,
                FrameFormat::Vtu => w.write_particles_vtu(t, frame)?,
            };
        }
        if let Some(foam) = &self.foam {
            let mut ff = vec![
                if D::N == 2 { CellField::vector2("U", [&uc[0], &uc[1]]) } else { CellField::vector3("U", [&uc[0], &uc[1], &uc[2]]) },
                CellField::scalar("p", &p),
            ];
            if let Some(a) = &alpha {
                ff.push(CellField::scalar("alpha.solid", a));
            }
            foam.write_fields(t, &ff)?;
            if let Some(frame) = frame.as_ref() {
                foam.write_cloud(t, frame)?;
            }
        }
        Ok(())
    }
}

/// The particles as the adapters' plain frame (force: the hydrodynamic one).
pub fn particle_frame<D: Dim>(p: &dlm_core::particles::ParticleSystem<D>) -> adapters::ParticleFrame {
    let v3 = |v: D::Vector| D::to_xyz(v);
    use dem_collisions::Angular;
    adapters::ParticleFrame {
        id: p.particles.iter().map(|q| q.id as u64).collect(),
        position: p.particles.iter().map(|q| v3(q.position)).collect(),
        radius: p.particles.iter().map(|q| q.radius).collect(),
        velocity: p.particles.iter().map(|q| v3(q.velocity)).collect(),
        angular_velocity: p.particles.iter().map(|q| q.angular_velocity.to_xyz()).collect(),
        force: p.particles.iter().map(|q| v3(q.force)).collect(),
    }
}
