//! The `[particles]` table of a scene, and its validation into [`ParticlesParams`].
//!
//! ```toml
//! [particles]
//! radius = 0.05          # defaults for every particle below (each may override them)
//! density = 1.1
//! kind = "free"          # free | fixed | prescribed
//! samples = 4            # sub-cell samples per axis of the footprint (optional)
//! retraction = 0.3       # optional; the default depends on the surface: markers lie at R − (a + b h/R) h
//!                        # (a = 0.28, b = 0.40 in 2D; 0.30, 0.45 in 3D), a constant retraction when given;
//!                        # the volume fraction's footprint is drawn at R − retraction·h (default 0.15 / 0.175)
//! min_fraction = 0.05    # faces with a smaller solid fraction are left out (optional)
//! boundary = "markers"   # the default; or "volume-fraction" or "interpolated" (sharp interface); see SurfaceTreatment
//!
//! [[particles.list]]
//! position = [1.0, 7.2]
//! velocity = [0.0, 0.0]            # optional, default at rest
//! angular_velocity = [0.0]         # optional; 1 component in 2D, 3 in 3D
//!
//! [[particles.list]]
//! position = [4.0, 4.0]
//! kind = "prescribed"
//! motion = { angular_velocity = [2.0], frequency = 0.0 }
//!
//! [particles.lattice]              # regular array: origin + spacing ⊙ (i, j, k)
//! origin = [0.05, 4.05]
//! spacing = [0.1, 0.1]
//! count = [80, 80]
//! jitter = 0.1           # optional: each site moved at random within 0.1 of the pitch (default 0)
//! seed = 7               # optional: the jitter's seed (default 0)
//! ```
//!
//! Ids: the list first (in order), then the lattice (x fastest). A prescribed motion is
//! `V(t) = velocity + velocity_amplitude · sin(2π·frequency·t + phase)`, and likewise for ω.

use super::particle::{Motion, Particle, PrescribedMotion};
use std::path::{Path, PathBuf};
use super::particle_system::ParticleSystem;
use crate::grid::{Boundaries, MacGrid};
use dem_collisions::{Angular, Dim};
use serde::{Deserialize, Serialize};

/// How a particle's motion is decided.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum KindConfig {
    /// Newton–Euler with the fluid (the default: what a sedimentation scene means).
    #[default]
    Free,
    /// Held at rest.
    Fixed,
    /// Given velocity and angular velocity (needs `motion`).
    Prescribed,
}

/// A prescribed motion (all keys optional, default 0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {
    /// Mean velocity (D components).
    pub velocity: Option<Vec<f64>>,
    /// Amplitude of the sinusoidal part of the velocity (D components).
    pub velocity_amplitude: Option<Vec<f64>>,
    /// Mean angular velocity (1 component in 2D, 3 in 3D).
    pub angular_velocity: Option<Vec<f64>>,
    /// Amplitude of the sinusoidal part of the angular velocity.
    pub angular_amplitude: Option<Vec<f64>>,
    /// Frequency (cycles per time unit); 0 gives constant motion.
    pub frequency: Option<f64>,
    /// Phase (radians).
    pub phase: Option<f64>,
}

/// One particle of `particles.list`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ParticleConfig {
    /// Centre (D components).
    pub position: Vec<f64>,
    /// Initial velocity (D components; default 0).
    pub velocity: Option<Vec<f64>>,
    /// Initial angular velocity (1 component in 2D, 3 in 3D; default 0).
    pub angular_velocity: Option<Vec<f64>>,
    /// Radius (default: `particles.radius`).
    pub radius: Option<f64>,
    /// Density (default: `particles.density`).
    pub density: Option<f64>,
    /// Kind (default: `particles.kind`).
    pub kind: Option<KindConfig>,
    /// Prescribed motion (default: `particles.motion`).
    pub motion: Option<MotionConfig>,
}

/// A regular array `origin + spacing ⊙ (i, j, k)`, `0 ≤ i < count[0]`, ….
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct LatticeConfig {
    /// Centre of the first particle (D components).
    pub origin: Vec<f64>,
    /// Pitch per axis (D components).
    pub spacing: Vec<f64>,
    /// Particles per axis (D components).
    pub count: Vec<usize>,
    /// Radius (default: `particles.radius`).
    pub radius: Option<f64>,
    /// Density (default: `particles.density`).
    pub density: Option<f64>,
    /// Kind (default: `particles.kind`).
    pub kind: Option<KindConfig>,
    /// Prescribed motion (default: `particles.motion`).
    pub motion: Option<MotionConfig>,
    /// Random displacement of every site, uniform in the disk (ball) of radius `jitter`·p around
    /// it, p the smallest pitch (default 0: the regular lattice). At most (p − 2R)/(2p), so that
    /// no two particles can touch.
    pub jitter: Option<f64>,
    /// Seed of the jitter's random stream (ChaCha8; default 0): the same seed gives the same
    /// positions on every machine.
    pub seed: Option<u64>,
}

/// The `[particles]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ParticlesConfig {
    /// Default radius.
    pub radius: Option<f64>,
    /// Default density.
    pub density: Option<f64>,
    /// Default kind (free when absent).
    pub kind: Option<KindConfig>,
    /// Default prescribed motion.
    pub motion: Option<MotionConfig>,
    /// Sub-cell samples per axis for the solid fraction (default 4: see `footprint`).
    pub samples: Option<usize>,
    /// Retraction in cells; its default depends on the surface ([`super::default_retraction_for`]).
    /// Markers (the default surface) lie on the sphere of radius R − (a + b h/R)·h, by default
    /// a = [`super::DEFAULT_MARKER_RETRACTION`] (0.28 for disks, 0.30 for spheres) and
    /// b = [`super::DEFAULT_MARKER_CURVATURE`] (0.40, 0.45); a value given here replaces a + b h/R
    /// by that constant. The volume fraction's footprint is the ball of radius R − retraction·h,
    /// by default [`super::default_retraction`] (0.15 for disks, 0.175 for spheres). Both are
    /// calibrations: see the particles module doc and docs/surface-study.md.
    pub retraction: Option<f64>,
    /// Smallest solid fraction of a face in the constraint (default
    /// [`super::DEFAULT_MIN_FRACTION`]; used by the volume fraction only).
    pub min_fraction: Option<f64>,
    /// Surface treatment: "markers" (default), "volume-fraction", or "interpolated" (sharp
    /// interface; the retraction and min_fraction are then unused). See [`super::SurfaceTreatment`].
    pub boundary: Option<super::SurfaceTreatment>,
    /// Individual particles.
    #[serde(default)]
    pub list: Vec<ParticleConfig>,
    /// A regular array of particles.
    pub lattice: Option<LatticeConfig>,
    /// Particles from a packed bed: a LIGGGHTS-style `dump custom` file (`dlm bed` or LIGGGHTS).
    pub bed: Option<BedFileConfig>,
    /// Overlap allowed between particles and with the walls, as a fraction of the smaller
    /// radius (default 0; with a `bed`, 0.02: DEM packings rest with small contact overlaps).
    pub overlap_tolerance: Option<f64>,
}

/// `[particles.bed]`: initial particles from a packing file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BedFileConfig {
    /// The dump file (the last snapshot is used); relative paths are relative to the scene file.
    pub file: String,
    /// Length factor from the file's units to the scene's (e.g. 100 for a SI dump in a cgs
    /// scene); default 1.
    pub scale: Option<f64>,
    /// Added to every (scaled) position; default 0.
    pub offset: Option<Vec<f64>>,
    /// Density (default: `particles.density`).
    pub density: Option<f64>,
    /// Kind (default: `particles.kind`).
    pub kind: Option<KindConfig>,
    /// Radius of every particle, replacing the file's (default: the file's radius × scale).
    /// E.g. a bed poured with spheres enlarged by a contact model's security zone, so that the
    /// run starts with the zone's gap between neighbours.
    pub radius: Option<f64>,
}

/// One validated particle, the same for both dimensions (trailing components 0; in 2D the
/// angular velocity is the z component).
#[derive(Clone, Debug, PartialEq)]
pub struct ParticleSpec {
    /// Radius.
    pub radius: f64,
    /// Density.
    pub density: f64,
    /// Centre.
    pub position: [f64; 3],
    /// Initial velocity.
    pub velocity: [f64; 3],
    /// Initial angular velocity.
    pub angular_velocity: [f64; 3],
    /// How it moves.
    pub motion: Motion,
}

impl ParticleSpec {
    /// The particle with id `id`.
    pub fn to_particle<D: Dim>(&self, id: usize) -> Particle<D> {
        let mut p = Particle::<D>::new(id, self.radius, self.density, D::from_slice(&self.position[..D::N]), self.motion.clone());
        p.velocity = D::from_slice(&self.velocity[..D::N]);
        p.angular_velocity = D::AngVector::from_xyz(self.angular_velocity);
        p
    }
}

/// Validated particle set.
#[derive(Clone, Debug, PartialEq)]
pub struct ParticlesParams {
    /// Particles in id order.
    pub particles: Vec<ParticleSpec>,
    /// Footprint samples per axis.
    pub samples: usize,
    /// Footprint retraction, in cells.
    pub retraction: f64,
    /// The marker surface's curvature term (zero for the other surfaces, or when the scene
    /// gives `retraction`).
    pub marker_curvature: f64,
    /// Smallest solid fraction of a face in the constraint.
    pub min_fraction: f64,
    /// Surface treatment.
    pub boundary: super::SurfaceTreatment,
    /// Where each particle came from (`particles.list[3]`, `particles.lattice[12]`), for messages.
    pub keys: Vec<String>,
    /// The bed file, resolved against the scene's folder (`particles.bed.file`), if any.
    pub bed: Option<PathBuf>,
}

/// Bytes held per particle outside its footprint: the particle, the system's per-particle
/// vectors (loads, resistances, running maxima) and its key; measured from the types, rounded
/// up.
pub const BYTES_PER_PARTICLE: f64 = 512.0;

/// Bytes held per footprint face: the face weight, its cached copy, and the lagged multiplier.
pub const BYTES_PER_FOOTPRINT_FACE: f64 = 160.0;

/// Most particles a lattice may make: at [`BYTES_PER_PARTICLE`] alone, 10⁹ particles need
/// 0.5 TB, beyond the machines this runs on.
pub const MAX_LATTICE_PARTICLES: f64 = 1e9;

/// Estimated memory of `n` particles of radius `radius` on cells of size `h` in `dim`
/// dimensions, bytes: the per-particle state and the footprint faces, `dim` components times
/// the cells of the ball of radius R + h (the footprint's reach).
pub fn particle_memory(n: f64, radius: f64, h: f64, dim: usize) -> f64 {
    let r = radius / h + 1.0;
    let cells = if dim == 3 { 4.0 / 3.0 * std::f64::consts::PI * r * r * r } else { std::f64::consts::PI * r * r };
    n * (BYTES_PER_PARTICLE + dim as f64 * cells * BYTES_PER_FOOTPRINT_FACE)
}

impl ParticlesParams {
    /// Estimated memory of the particles and their footprints on cells of size `h`, bytes.
    pub fn memory_estimate(&self, h: f64, dim: usize) -> f64 {
        self.particles.iter().map(|p| particle_memory(1.0, p.radius, h, dim)).sum()
    }
}

/// The scene context a `[particles]` table is checked in.
#[derive(Clone, Copy, Debug)]
pub struct ParticlesContext<'a> {
    /// Folder of the scene file (relative bed paths are relative to it).
    pub scene_dir: &'a Path,
    /// Bytes the particles may use (what is left of the machine's memory after the grid), or
    /// `None` where unknown.
    pub memory_budget: Option<f64>,
}

impl Default for ParticlesContext<'_> {
    fn default() -> Self {
        Self { scene_dir: Path::new("."), memory_budget: None }
    }
}

/// An invalid `[particles]` table.
#[derive(Debug, thiserror::Error)]
pub enum ParticleConfigError {
    /// A value is missing or out of range.
    #[error("{key} {message}")]
    Invalid {
        /// Full key, e.g. `particles.list[3].radius`.
        key: String,
        /// What was expected.
        message: String,
    },
    /// A particle does not fit in the box.
    #[error("{key} (id {id}) is not inside the box: {message}")]
    OutsideBox {
        /// Which particle.
        key: String,
        /// Its id.
        id: usize,
        /// Details.
        message: String,
    },
    /// Two particles overlap.
    #[error("{key_a} (id {id_a}) and {key_b} (id {id_b}) overlap: centre distance {distance} < sum of radii {sum}")]
    Overlap {
        /// First particle.
        key_a: String,
        /// Its id.
        id_a: usize,
        /// Second particle.
        key_b: String,
        /// Its id.
        id_b: usize,
        /// Centre distance (minimum image on periodic axes).
        distance: f64,
        /// R_a + R_b.
        sum: f64,
    },
    /// The bed file could not be read.
    #[error("particles.bed.file: cannot read the packing: {error}")]
    Bed {
        /// The reader's error (names the file and line; shown in the message, so not repeated
        /// as a source).
        error: dem_collisions::BedError,
    },
}

fn invalid(key: impl Into<String>, message: impl Into<String>) -> ParticleConfigError {
    ParticleConfigError::Invalid { key: key.into(), message: message.into() }
}

fn vector<D: Dim>(key: &str, v: &Option<Vec<f64>>) -> Result<[f64; 3], ParticleConfigError> {
    let mut out = [0.0; 3];
    if let Some(v) = v {
        if v.len() != D::N {
            return Err(invalid(key, format!("must have {} components, found {}", D::N, v.len())));
        }
        for (a, x) in v.iter().enumerate() {
            if !x.is_finite() {
                return Err(invalid(key, "must be finite"));
            }
            out[a] = *x;
        }
    }
    Ok(out)
}

fn angular<D: Dim>(key: &str, v: &Option<Vec<f64>>) -> Result<[f64; 3], ParticleConfigError> {
    let na = if D::N == 2 { 1 } else { 3 };
    let mut out = [0.0; 3];
    if let Some(v) = v {
        if v.len() != na {
            return Err(invalid(key, format!("must have {na} component(s) in {}, found {}", D::NAME, v.len())));
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(invalid(key, "must be finite"));
        }
        if D::N == 2 {
            out[2] = v[0];
        } else {
            out.copy_from_slice(v);
        }
    }
    Ok(out)
}

fn motion<D: Dim>(key: &str, m: &MotionConfig) -> Result<PrescribedMotion, ParticleConfigError> {
    let frequency = m.frequency.unwrap_or(0.0);
    if !(frequency.is_finite() && frequency >= 0.0) {
        return Err(invalid(format!("{key}.frequency"), "must be finite and >= 0"));
    }
    let phase = m.phase.unwrap_or(0.0);
    if !phase.is_finite() {
        return Err(invalid(format!("{key}.phase"), "must be finite"));
    }
    Ok(PrescribedMotion {
        velocity: vector::<D>(&format!("{key}.velocity"), &m.velocity)?,
        velocity_amplitude: vector::<D>(&format!("{key}.velocity_amplitude"), &m.velocity_amplitude)?,
        angular_velocity: angular::<D>(&format!("{key}.angular_velocity"), &m.angular_velocity)?,
        angular_amplitude: angular::<D>(&format!("{key}.angular_amplitude"), &m.angular_amplitude)?,
        frequency,
        phase,
    })
}

/// Shared per-particle fields after defaults.
struct Common<'a> {
    radius: Option<f64>,
    density: Option<f64>,
    kind: Option<KindConfig>,
    motion: Option<&'a MotionConfig>,
}

impl ParticlesConfig {
    fn resolve<D: Dim>(&self, key: &str, c: Common<'_>) -> Result<(f64, f64, Motion), ParticleConfigError> {
        let radius = c.radius.or(self.radius).ok_or_else(|| {
            invalid(format!("{key}.radius"), "is missing (and no default particles.radius is set)")
        })?;
        if !(radius.is_finite() && radius > 0.0) {
            return Err(invalid(format!("{key}.radius"), "must be > 0"));
        }
        let density = c.density.or(self.density).ok_or_else(|| {
            invalid(format!("{key}.density"), "is missing (and no default particles.density is set)")
        })?;
        if !(density.is_finite() && density > 0.0) {
            return Err(invalid(format!("{key}.density"), "must be > 0"));
        }
        let kind = c.kind.or(self.kind).unwrap_or_default();
        let m = match kind {
            KindConfig::Free => Motion::Free,
            KindConfig::Fixed => Motion::Fixed,
            KindConfig::Prescribed => {
                let Some(mc) = c.motion.or(self.motion.as_ref()) else {
                    return Err(invalid(format!("{key}.motion"), "is required when kind = \"prescribed\""));
                };
                Motion::Prescribed(motion::<D>(&format!("{key}.motion"), mc)?)
            }
        };
        Ok((radius, density, m))
    }

    /// Validate against the box of `grid` (with its boundary conditions): every value in range,
    /// every particle inside the box (its whole ball on non-periodic axes, its centre in
    /// `[lo, hi)` on periodic ones) and at least about one cell in radius (a smaller ball has
    /// no footprint), no two particles overlapping (minimum image on periodic axes), and their
    /// memory within `ctx.memory_budget` — estimated from the counts before any particle is
    /// made. The pair check sorts the centres into cells of the largest diameter: O(N).
    pub fn validate<D: Dim>(&self, grid: &MacGrid<D>, bcs: &Boundaries, ctx: ParticlesContext<'_>) -> Result<ParticlesParams, ParticleConfigError> {
        let samples = self.samples.unwrap_or(super::footprint::DEFAULT_SAMPLES);
        if !(1..=16).contains(&samples) {
            return Err(invalid("particles.samples", "must be in 1..=16"));
        }
        let retraction = self.retraction.unwrap_or(super::default_retraction_for(self.boundary.unwrap_or_default(), D::N));
        // A retraction given in the scene is used as it is; the default keeps the curvature term.
        let marker_curvature = if self.retraction.is_some() { 0.0 } else { super::default_marker_curvature_for(self.boundary.unwrap_or_default(), D::N) };
        if !(0.0..1.0).contains(&retraction) {
            return Err(invalid("particles.retraction", "must be in [0, 1) (cells)"));
        }
        let min_fraction = self.min_fraction.unwrap_or(super::DEFAULT_MIN_FRACTION);
        if !(0.0..1.0).contains(&min_fraction) {
            return Err(invalid("particles.min_fraction", "must be in [0, 1)"));
        }
        let h = grid.h;
        // A ball smaller than about one cell covers few faces, or none, with the solid fraction
        // the constraint needs (on the ball of radius R − retraction·h): it would fall through a
        // fluid that never feels it.
        let resolved = |key: &str, radius: f64| -> Result<(), ParticleConfigError> {
            if radius < h {
                return Err(invalid(
                    key,
                    format!(
                        "is {radius}, below one cell (h = {h}): such a ball constrains few fluid faces, or none at all (it would fall through a fluid \
                         that never feels it); refine the grid or use larger particles"
                    ),
                ));
            }
            Ok(())
        };
        let too_much = |key: String, what: String, bytes: f64, avail: f64| {
            invalid(
                key,
                format!(
                    "{what}, which with their footprints need about {:.1} GB, but only {:.1} GB of memory is left after the grid",
                    bytes / 1e9,
                    avail.max(0.0) / 1e9
                ),
            )
        };
        let mut particles: Vec<ParticleSpec> = Vec::new();
        let mut keys = Vec::new();
        let mut used = 0.0;
        for (i, pc) in self.list.iter().enumerate() {
            let key = format!("particles.list[{i}]");
            let position = vector::<D>(&format!("{key}.position"), &Some(pc.position.clone()))?;
            let (radius, density, motion) = self.resolve::<D>(
                &key,
                Common { radius: pc.radius, density: pc.density, kind: pc.kind, motion: pc.motion.as_ref() },
            )?;
            resolved(&format!("{key}.radius"), radius)?;
            let velocity = vector::<D>(&format!("{key}.velocity"), &pc.velocity)?;
            let angular_velocity = angular::<D>(&format!("{key}.angular_velocity"), &pc.angular_velocity)?;
            used += particle_memory(1.0, radius, h, D::N);
            particles.push(ParticleSpec { radius, density, position, velocity, angular_velocity, motion });
            keys.push(key);
        }
        let left = |used: f64| ctx.memory_budget.map(|b| b - used);
        if let Some(avail) = ctx.memory_budget
            && used > avail
        {
            return Err(too_much("particles.list".into(), format!("gives {} particles", particles.len()), used, avail));
        }
        if let Some(l) = &self.lattice {
            let key = "particles.lattice";
            let origin = vector::<D>(&format!("{key}.origin"), &Some(l.origin.clone()))?;
            let spacing = vector::<D>(&format!("{key}.spacing"), &Some(l.spacing.clone()))?;
            if l.count.len() != D::N {
                return Err(invalid(format!("{key}.count"), format!("must have {} components, found {}", D::N, l.count.len())));
            }
            let (radius, density, motion) = self.resolve::<D>(
                key,
                Common { radius: l.radius, density: l.density, kind: l.kind, motion: l.motion.as_ref() },
            )?;
            resolved(&format!("{key}.radius"), radius)?;
            let mut count = [1usize; 3];
            count[..D::N].copy_from_slice(&l.count);
            if count.contains(&0) {
                return Err(invalid(format!("{key}.count"), "must be >= 1 along every axis"));
            }
            let n: f64 = count.iter().map(|&c| c as f64).product();
            let bytes = particle_memory(n, radius, h, D::N);
            if let Some(avail) = left(used)
                && bytes > avail
            {
                return Err(too_much(format!("{key}.count"), format!("gives {n:e} particles"), bytes, avail));
            }
            // Where the machine's memory is unknown, a bound all the same (the loop below
            // would otherwise run for as long as the count says).
            if n > MAX_LATTICE_PARTICLES {
                return Err(invalid(format!("{key}.count"), format!("gives {n:e} particles, more than {MAX_LATTICE_PARTICLES:e}")));
            }
            used += bytes;
            // The jitter, as a distance: a fraction of the smallest pitch among the axes that
            // have more than one site.
            let jitter = l.jitter.unwrap_or(0.0);
            let pitch = (0..D::N).filter(|&a| count[a] > 1).map(|a| spacing[a].abs()).fold(f64::INFINITY, f64::min);
            if !jitter.is_finite() || jitter < 0.0 {
                return Err(invalid(format!("{key}.jitter"), format!("must be a fraction of the pitch >= 0, got {jitter}")));
            }
            if jitter > 0.0 && pitch.is_finite() && jitter > (pitch - 2.0 * radius) / (2.0 * pitch) {
                return Err(invalid(
                    format!("{key}.jitter"),
                    format!(
                        "{jitter} would let neighbours touch: with the pitch {pitch} and the radius {radius} it must be at most (p − 2R)/(2p) = {:.4}",
                        ((pitch - 2.0 * radius) / (2.0 * pitch)).max(0.0)
                    ),
                ));
            }
            let reach = if pitch.is_finite() { jitter * pitch } else { 0.0 };
            let mut rng = <rand_chacha::ChaCha8Rng as rand_chacha::rand_core::SeedableRng>::seed_from_u64(l.seed.unwrap_or(0));
            let mut k = 0;
            for kz in 0..count[2] {
                for j in 0..count[1] {
                    for i in 0..count[0] {
                        let ijk = [i, j, kz];
                        let mut position = [0.0; 3];
                        let shift = if reach > 0.0 { uniform_in_ball::<D>(&mut rng, reach) } else { [0.0; 3] };
                        for a in 0..D::N {
                            position[a] = origin[a] + spacing[a] * ijk[a] as f64 + shift[a];
                        }
                        particles.push(ParticleSpec { radius, density, position, velocity: [0.0; 3], angular_velocity: [0.0; 3], motion: motion.clone() });
                        keys.push(format!("{key}[{k}]"));
                        k += 1;
                    }
                }
            }
        }
        let mut bed_path = None;
        if let Some(b) = &self.bed {
            let key = "particles.bed";
            let scale = b.scale.unwrap_or(1.0);
            if !(scale.is_finite() && scale > 0.0) {
                return Err(invalid(format!("{key}.scale"), format!("must be > 0, got {scale}")));
            }
            let offset = match &b.offset {
                Some(_) => vector::<D>(&format!("{key}.offset"), &b.offset)?,
                None => [0.0; 3],
            };
            if let Some(r) = b.radius
                && !(r.is_finite() && r > 0.0)
            {
                return Err(invalid(format!("{key}.radius"), format!("must be > 0, got {r}")));
            }
            let file = resolve_bed_path(&b.file, ctx.scene_dir);
            let frame = dem_collisions::read_dump(&file).map_err(|error| ParticleConfigError::Bed { error })?;
            if frame.atoms.is_empty() {
                return Err(invalid(format!("{key}.file"), format!("{}: the packing has no particles", file.display())));
            }
            let (_, density, motion) = self.resolve::<D>(
                key,
                Common { radius: Some(b.radius.unwrap_or(frame.atoms[0].radius * scale)), density: b.density, kind: b.kind, motion: None },
            )?;
            let r_max = frame.atoms.iter().map(|a| b.radius.unwrap_or(a.radius * scale)).fold(0.0, f64::max);
            if let Some(avail) = left(used) {
                let bytes = particle_memory(frame.atoms.len() as f64, r_max, h, D::N);
                if bytes > avail {
                    return Err(too_much(format!("{key}.file"), format!("{}: {} particles", file.display(), frame.atoms.len()), bytes, avail));
                }
            }
            for a in &frame.atoms {
                let radius = b.radius.unwrap_or(a.radius * scale);
                if !(radius.is_finite() && radius > 0.0) {
                    return Err(invalid(format!("{key}.file"), format!("{}:{}: atom id {} has radius {}", file.display(), a.line, a.id, a.radius)));
                }
                resolved(&format!("{key}.file: {}:{}: atom id {}: radius", file.display(), a.line, a.id), radius)?;
                let mut position = [0.0; 3];
                let mut velocity = [0.0; 3];
                for d in 0..D::N {
                    position[d] = a.x[d] * scale + offset[d];
                    velocity[d] = a.v[d] * scale;
                }
                particles.push(ParticleSpec { radius, density, position, velocity, angular_velocity: [0.0; 3], motion: motion.clone() });
                keys.push(format!("{key}.file {}:{}: atom id {}", file.display(), a.line, a.id));
            }
            bed_path = Some(file);
        }
        if particles.is_empty() {
            return Err(invalid(
                "particles",
                "is empty: give at least one particle in `list`, a `lattice` or a `bed` (or remove the table for a fluid-only run)",
            ));
        }
        let tol = self.overlap_tolerance.unwrap_or(if self.bed.is_some() { 0.02 } else { 0.0 });
        if !(tol.is_finite() && (0.0..0.5).contains(&tol)) {
            return Err(invalid("particles.overlap_tolerance", format!("must be in [0, 0.5), got {tol}")));
        }
        // Inside the box.
        for (id, (p, key)) in particles.iter().zip(&keys).enumerate() {
            for a in 0..D::N {
                let lo = grid.origin[a];
                let hi = lo + grid.length(a);
                let x = p.position[a];
                let ok = if bcs.is_periodic(a) {
                    x >= lo && x < hi
                } else {
                    x - p.radius * (1.0 - tol) >= lo && x + p.radius * (1.0 - tol) <= hi
                };
                if !ok {
                    let ax = ["x", "y", "z"][a];
                    return Err(ParticleConfigError::OutsideBox {
                        key: key.clone(),
                        id,
                        message: format!(
                            "{ax} = {x} with radius {} but the box spans [{lo}, {hi}] along {ax}{}",
                            p.radius,
                            if bcs.is_periodic(a) { " (periodic: the centre must lie in [lo, hi))" } else { "" }
                        ),
                    });
                }
            }
        }
        if let Some((i, j, distance)) = first_overlap::<D>(&particles, grid, bcs, tol) {
            return Err(ParticleConfigError::Overlap {
                key_a: keys[i].clone(),
                id_a: i,
                key_b: keys[j].clone(),
                id_b: j,
                distance,
                sum: particles[i].radius + particles[j].radius,
            });
        }
        Ok(ParticlesParams {
            particles,
            samples,
            retraction,
            marker_curvature,
            min_fraction,
            boundary: self.boundary.unwrap_or_default(),
            keys,
            bed: bed_path,
        })
    }
}

/// A bed file's path as the scene gives it, resolved against the scene's folder when relative.
pub fn resolve_bed_path(file: &str, scene_dir: &Path) -> PathBuf {
    let f = Path::new(file);
    if f.is_relative() { scene_dir.join(f) } else { f.to_path_buf() }
}

/// The first overlapping pair (i < j, lowest i then j) and its centre distance, if any. Centres
/// are binned into cubic cells of the largest diameter (every overlapping pair then lies in
/// neighbouring cells; minimum image on periodic axes), so the check is O(N) for a bed.
fn first_overlap<D: Dim>(particles: &[ParticleSpec], grid: &MacGrid<D>, bcs: &Boundaries, tol: f64) -> Option<(usize, usize, f64)> {
    let r_max = particles.iter().map(|p| p.radius).fold(0.0, f64::max);
    let size = 2.0 * r_max;
    let mut n = [1usize; 3];
    for (a, na) in n.iter_mut().enumerate().take(D::N) {
        *na = ((grid.length(a) / size).floor() as usize).clamp(1, 1 << 20);
    }
    let cell_of = |p: &ParticleSpec| -> [usize; 3] {
        let mut c = [0usize; 3];
        for a in 0..D::N {
            let t = ((p.position[a] - grid.origin[a]) / grid.length(a) * n[a] as f64).floor();
            c[a] = t.clamp(0.0, (n[a] - 1) as f64) as usize;
        }
        c
    };
    let mut bins: std::collections::HashMap<[usize; 3], Vec<usize>> = std::collections::HashMap::new();
    for (i, p) in particles.iter().enumerate() {
        bins.entry(cell_of(p)).or_default().push(i);
    }
    let mut found: Option<(usize, usize, f64)> = None;
    for (i, pa) in particles.iter().enumerate() {
        let c = cell_of(pa);
        let mut offs = [[0isize; 3]; 27];
        let mut m = 0;
        for dz in -1..=1isize {
            for dy in -1..=1isize {
                for dx in -1..=1isize {
                    let d = [dx, dy, dz];
                    if (D::N..3).any(|a| d[a] != 0) {
                        continue;
                    }
                    offs[m] = d;
                    m += 1;
                }
            }
        }
        let mut seen: Vec<[usize; 3]> = Vec::with_capacity(27);
        for d in &offs[..m] {
            let mut q = [0usize; 3];
            let mut inside = true;
            for a in 0..3 {
                let k = c[a] as isize + d[a];
                q[a] = if k >= 0 && (k as usize) < n[a] {
                    k as usize
                } else if a < D::N && bcs.is_periodic(a) {
                    k.rem_euclid(n[a] as isize) as usize
                } else {
                    inside = false;
                    0
                };
            }
            if !inside || seen.contains(&q) {
                continue;
            }
            seen.push(q);
            for &j in bins.get(&q).map_or(&[][..], |v| &v[..]) {
                if j <= i {
                    continue;
                }
                let pb = &particles[j];
                let mut d2 = 0.0;
                for a in 0..D::N {
                    let mut d = pb.position[a] - pa.position[a];
                    if bcs.is_periodic(a) {
                        d = dem_collisions::minimum_image(d, grid.length(a));
                    }
                    d2 += d * d;
                }
                let allowed = pa.radius + pb.radius - tol * pa.radius.min(pb.radius);
                if d2 < allowed * allowed && found.is_none_or(|(fi, fj, _)| (i, j) < (fi, fj)) {
                    found = Some((i, j, d2.sqrt()));
                }
            }
        }
        if found.is_some_and(|(fi, _, _)| fi == i) {
            return found;
        }
    }
    found
}

impl<D: Dim> ParticleSystem<D> {
    /// Build the system from validated parameters.
    pub fn from_params(params: &ParticlesParams) -> Self {
        let mut s = Self::new(params.particles.iter().enumerate().map(|(id, p)| p.to_particle::<D>(id)).collect());
        s.samples = params.samples;
        s.retraction = params.retraction;
        s.marker_curvature = params.marker_curvature;
        s.min_fraction = params.min_fraction;
        s.boundary = params.boundary;
        s
    }
}

/// A point uniform in the disk (ball) of radius `r` about the origin (rejection from the cube).
fn uniform_in_ball<D: Dim>(rng: &mut rand_chacha::ChaCha8Rng, r: f64) -> [f64; 3] {
    use rand_chacha::rand_core::RngCore;
    loop {
        let mut x = [0.0; 3];
        for v in x.iter_mut().take(D::N) {
            // 53 random bits → [0, 1), then → [−1, 1).
            *v = 2.0 * ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64) - 1.0;
        }
        if x.iter().map(|v| v * v).sum::<f64>() <= 1.0 {
            return x.map(|v| v * r);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_collisions::{D2, D3};

    fn grid<D: Dim>() -> MacGrid<D> {
        MacGrid::<D>::new(&[10, 10, 10], 0.1, &[0.0, 0.0, 0.0])
    }

    /// The lattice's jitter: every particle within jitter·p of its site and none touching
    /// another; the same seed gives the same positions, another seed others; no jitter gives the
    /// regular lattice; a jitter that would let neighbours touch, or a negative one, is refused
    /// by key.
    fn lattice_jitter<D: Dim>() {
        let pos = |x: f64| -> String { vec![format!("{x}"); D::N].join(", ") };
        let make = |extra: &str| {
            let text = format!(
                "radius = 0.1\ndensity = 1.0\nkind = \"fixed\"\n[lattice]\norigin = [{}]\nspacing = [{}]\ncount = [{}]\n{extra}",
                pos(0.2),
                pos(0.3),
                vec!["3"; D::N].join(", ")
            );
            toml::from_str::<ParticlesConfig>(&text).unwrap().validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext::default())
        };
        let sites: Vec<[f64; 3]> = make("").unwrap().particles.iter().map(|p| p.position).collect();
        let a = make("jitter = 0.15\nseed = 3\n").unwrap();
        let b = make("jitter = 0.15\nseed = 3\n").unwrap();
        let c = make("jitter = 0.15\nseed = 4\n").unwrap();
        assert_eq!(a.particles, b.particles);
        assert_ne!(a.particles, c.particles);
        let dist = |x: &[f64; 3], y: &[f64; 3]| (0..D::N).map(|k| (x[k] - y[k]).powi(2)).sum::<f64>().sqrt();
        let mut moved: f64 = 0.0;
        for (p, s) in a.particles.iter().zip(&sites) {
            let d = dist(&p.position, s);
            assert!(d <= 0.15 * 0.3 + 1e-12, "moved {d}");
            moved = moved.max(d);
        }
        assert!(moved > 0.01, "nothing moved: {moved}");
        for (i, p) in a.particles.iter().enumerate() {
            for q in &a.particles[i + 1..] {
                assert!(dist(&p.position, &q.position) > 0.2, "touching");
            }
        }
        for (extra, what) in [("jitter = 0.2\n", "would let neighbours touch"), ("jitter = -0.1\n", ">= 0")] {
            let e = make(extra).unwrap_err().to_string();
            assert!(e.starts_with("particles.lattice.jitter") && e.contains(what), "{e}");
        }
    }

    #[test]
    fn lattice_jitter_2d() {
        lattice_jitter::<D2>();
    }
    #[test]
    fn lattice_jitter_3d() {
        lattice_jitter::<D3>();
    }

    fn check<D: Dim>() {
        let pos = |x: f64| -> String { vec![format!("{x}"); D::N].join(", ") };
        let ang = if D::N == 2 { "[1.0]" } else { "[0.0, 0.0, 1.0]" };
        let text = format!(
            "radius = 0.1\ndensity = 2.0\n[[list]]\nposition = [{}]\n[[list]]\nposition = [{}]\nkind = \"prescribed\"\nmotion = {{ angular_velocity = {ang}, frequency = 1.0 }}\n",
            pos(0.3),
            pos(0.7)
        );
        let cfg: ParticlesConfig = toml::from_str(&text).unwrap();
        let p = cfg.validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext::default()).unwrap();
        assert_eq!(p.particles.len(), 2);
        assert!(matches!(p.particles[1].motion, Motion::Prescribed(_)));

        // A negative radius names its key.
        let mut bad = cfg.clone();
        bad.list[1].radius = Some(-1.0);
        let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext::default()).unwrap_err();
        assert_eq!(e.to_string(), "particles.list[1].radius must be > 0");
        // Overlap names both.
        let mut bad = cfg.clone();
        bad.list[1].position = vec![0.35; D::N];
        let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext::default()).unwrap_err().to_string();
        assert!(e.contains("particles.list[0]") && e.contains("particles.list[1]") && e.contains("overlap"), "{e}");
        // Outside the box.
        let mut bad = cfg.clone();
        bad.list[0].position = vec![0.05; D::N];
        let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext::default()).unwrap_err().to_string();
        assert!(e.contains("particles.list[0]") && e.contains("not inside the box"), "{e}");
        // ...which is fine on a periodic box.
        bad.validate::<D>(&grid::<D>(), &Boundaries::periodic(), ParticlesContext::default()).unwrap();
        // Wrong component count.
        let mut bad = cfg.clone();
        bad.list[0].position = vec![0.5; 4];
        let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext::default()).unwrap_err().to_string();
        assert!(e.starts_with("particles.list[0].position must have"), "{e}");
        // Prescribed without motion.
        let mut bad = cfg.clone();
        bad.list[1].motion = None;
        let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext::default()).unwrap_err().to_string();
        assert_eq!(e, "particles.list[1].motion is required when kind = \"prescribed\"");
        // Footprint keys: defaults, a value, and out-of-range values naming the key.
        // The default surface is the marker surface, with its own retraction a + b h/R.
        let k = if D::N == 2 { 0 } else { 1 };
        assert_eq!((p.retraction, p.marker_curvature, p.min_fraction), (super::super::DEFAULT_MARKER_RETRACTION[k], super::super::DEFAULT_MARKER_CURVATURE[k], super::super::DEFAULT_MIN_FRACTION));
        // The volume fraction's calibrated retraction, without curvature term.
        let mut vf = cfg.clone();
        vf.boundary = Some(super::super::SurfaceTreatment::VolumeFraction);
        let q = vf.validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext::default()).unwrap();
        assert_eq!((q.retraction, q.marker_curvature), (super::super::default_retraction(D::N), 0.0));
        let mut set = cfg.clone();
        set.retraction = Some(0.1);
        set.min_fraction = Some(0.2);
        let sys = ParticleSystem::<D>::from_params(&set.validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext::default()).unwrap());
        assert_eq!((sys.retraction, sys.marker_curvature, sys.min_fraction), (0.1, 0.0, 0.2));
        let bad_values = [(-0.1, 0.05, "particles.retraction"), (1.0, 0.05, "particles.retraction"), (f64::NAN, 0.05, "particles.retraction")];
        for (r, m, key) in bad_values.into_iter().chain([(0.1, 1.0, "particles.min_fraction"), (0.1, -1e-3, "particles.min_fraction")]) {
            let mut bad = cfg.clone();
            bad.retraction = Some(r);
            bad.min_fraction = Some(m);
            let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext::default()).unwrap_err().to_string();
            assert!(e.starts_with(key), "{e}");
        }
        // Surface treatment: default, the other value, and a bad one naming the choices.
        assert_eq!(p.boundary, super::super::SurfaceTreatment::Markers);
        let c: ParticlesConfig = toml::from_str("boundary = \"interpolated\"").unwrap();
        assert_eq!(c.boundary, Some(super::super::SurfaceTreatment::Interpolated));
        let e = toml::from_str::<ParticlesConfig>("boundary = \"sharp\"").unwrap_err().to_string();
        assert!(e.contains("boundary") && e.contains("volume-fraction") && e.contains("interpolated"), "{e}");
        // Unknown keys are rejected.
        assert!(toml::from_str::<ParticlesConfig>("radius = 1.0\nradiu = 2.0").is_err());
        // Lattice.
        let lat = format!(
            "radius = 0.1\ndensity = 1.0\nkind = \"fixed\"\n[lattice]\norigin = [{}]\nspacing = [{}]\ncount = [{}]\n",
            pos(0.12),
            pos(0.25),
            vec!["4"; D::N].join(", ")
        );
        let cfg: ParticlesConfig = toml::from_str(&lat).unwrap();
        let p = cfg.validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext::default()).unwrap();
        assert_eq!(p.particles.len(), 4usize.pow(D::N as u32));
        assert_eq!(p.keys[5], "particles.lattice[5]");
        let sys = ParticleSystem::<D>::from_params(&p);
        assert!(sys.particles.iter().all(|q| q.motion == Motion::Fixed));
    }
    /// Bounds: a sub-cell radius, an empty table and a lattice beyond the memory budget (or,
    /// with no budget known, beyond 10⁹ particles) are refused by key before any particle is
    /// made; the budget of a lattice that fits is its estimate.
    fn check_bounds<D: Dim>() {
        let pos = |x: f64| -> String { vec![format!("{x}"); D::N].join(", ") };
        let ctx = ParticlesContext::default();
        let small: ParticlesConfig = toml::from_str(&format!("radius = 0.09\ndensity = 2.0\n[[list]]\nposition = [{}]\n", pos(0.5))).unwrap();
        let e = small.validate::<D>(&grid::<D>(), &Boundaries::closed(), ctx).unwrap_err().to_string();
        assert!(e.starts_with("particles.list[0].radius is 0.09, below one cell (h = 0.1)"), "{e}");
        for text in ["radius = 0.1\ndensity = 2.0\n", "radius = 0.1\ndensity = 2.0\nlist = []\n"] {
            let c: ParticlesConfig = toml::from_str(text).unwrap();
            let e = c.validate::<D>(&grid::<D>(), &Boundaries::closed(), ctx).unwrap_err().to_string();
            assert!(e.starts_with("particles is empty"), "{e}");
        }
        let lat = |count: &str| -> ParticlesConfig {
            toml::from_str(&format!("radius = 0.1\ndensity = 1.0\n[lattice]\norigin = [{}]\nspacing = [{}]\ncount = [{}]\n", pos(0.12), pos(0.25), vec![count; D::N].join(", "))).unwrap()
        };
        let need = particle_memory(4f64.powi(D::N as i32), 0.1, 0.1, D::N);
        let tight = ParticlesContext { memory_budget: Some(0.99 * need), ..ctx };
        let e = lat("4").validate::<D>(&grid::<D>(), &Boundaries::closed(), tight).unwrap_err().to_string();
        assert!(e.starts_with("particles.lattice.count gives") && e.contains("GB of memory"), "{e}");
        let p = lat("4").validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext { memory_budget: Some(1.01 * need), ..ctx }).unwrap();
        assert!((p.memory_estimate(0.1, D::N) / need - 1.0).abs() < 1e-12);
        // 1e8 per axis: refused by the estimate at once (nothing is allocated).
        let e = lat("100000000").validate::<D>(&grid::<D>(), &Boundaries::closed(), ParticlesContext { memory_budget: Some(1e12), ..ctx }).unwrap_err().to_string();
        assert!(e.starts_with("particles.lattice.count gives 1e"), "{e}");
        // Without a known budget, a bound all the same.
        let e = lat("100000").validate::<D>(&grid::<D>(), &Boundaries::closed(), ctx).unwrap_err().to_string();
        assert!(e.starts_with("particles.lattice.count gives 1e") && e.contains("more than 1e9"), "{e}");
    }

    /// The binned overlap search finds the same first pair as the all-pairs search, on closed
    /// and periodic boxes, over random sets of mixed radii (a deterministic generator).
    fn check_overlap_search<D: Dim>() {
        let g = MacGrid::<D>::new(&[20, 20, 20], 0.1, &[0.0, 0.0, 0.0]);
        let mut state = 12345u64;
        let mut rnd = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for bcs in [Boundaries::closed(), Boundaries::periodic()] {
            for trial in 0..40 {
                let n = 5 + trial;
                let ps: Vec<ParticleSpec> = (0..n)
                    .map(|_| {
                        let radius = 0.1 + 0.15 * rnd();
                        let mut position = [0.0; 3];
                        for x in position.iter_mut().take(D::N) {
                            *x = 2.0 * rnd() * 0.999;
                        }
                        ParticleSpec { radius, density: 1.0, position, velocity: [0.0; 3], angular_velocity: [0.0; 3], motion: Motion::Free }
                    })
                    .collect();
                let brute = (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))).find(|&(i, j)| {
                    let mut d2 = 0.0;
                    for a in 0..D::N {
                        let mut d = ps[j].position[a] - ps[i].position[a];
                        if bcs.is_periodic(a) {
                            d -= 2.0 * (d / 2.0).round();
                        }
                        d2 += d * d;
                    }
                    d2 < (ps[i].radius + ps[j].radius).powi(2)
                });
                let binned = first_overlap::<D>(&ps, &g, &bcs, 0.0).map(|(i, j, _)| (i, j));
                assert_eq!(binned, brute, "trial {trial}");
            }
        }
    }

    #[test]
    fn bounds_2d() {
        check_bounds::<D2>();
        check_overlap_search::<D2>();
    }

    #[test]
    fn bounds_3d() {
        check_bounds::<D3>();
        check_overlap_search::<D3>();
    }

    #[test]
    fn config_validation_2d() {
        check::<D2>();
    }
    #[test]
    fn config_validation_3d() {
        check::<D3>();
    }
}
