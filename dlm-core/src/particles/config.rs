//! The `[particles]` table of a scene, and its validation into [`ParticlesParams`].
//!
//! ```toml
//! [particles]
//! radius = 0.05          # defaults for every particle below (each may override them)
//! density = 1.1
//! kind = "free"          # free | fixed | prescribed
//! samples = 4            # sub-cell samples per axis of the footprint (optional)
//! retraction = 0.15      # footprint drawn at R − retraction·h (optional; default 0.15 in 2D, 0.175 in 3D)
//! min_fraction = 0.05    # faces with a smaller solid fraction are left out (optional)
//! boundary = "volume-fraction"   # or "interpolated": sharp interface (optional; see SurfaceTreatment)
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
//! ```
//!
//! Ids: the list first (in order), then the lattice (x fastest). A prescribed motion is
//! `V(t) = velocity + velocity_amplitude · sin(2π·frequency·t + phase)`, and likewise for ω.

use super::particle::{Motion, Particle, PrescribedMotion};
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
    /// Footprint retraction in cells: the footprint is the ball of radius R − retraction·h
    /// (default [`super::default_retraction`]: 0.15 for disks, 0.175 for spheres, a calibration: see
    /// the particles module doc).
    pub retraction: Option<f64>,
    /// Smallest solid fraction of a face in the constraint (default
    /// [`super::DEFAULT_MIN_FRACTION`]).
    pub min_fraction: Option<f64>,
    /// Surface treatment: "volume-fraction" (default) or "interpolated" (sharp interface; the
    /// retraction and min_fraction are then unused). See [`super::SurfaceTreatment`].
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

/// Validated particle set.
#[derive(Clone, Debug, PartialEq)]
pub struct ParticlesParams<D: Dim> {
    /// Particles in id order.
    pub particles: Vec<Particle<D>>,
    /// Footprint samples per axis.
    pub samples: usize,
    /// Footprint retraction, in cells.
    pub retraction: f64,
    /// Smallest solid fraction of a face in the constraint.
    pub min_fraction: f64,
    /// Surface treatment.
    pub boundary: super::SurfaceTreatment,
    /// Where each particle came from (`particles.list[3]`, `particles.lattice[12]`), for messages.
    pub keys: Vec<String>,
}

/// An invalid `[particles]` table.
#[derive(Debug, thiserror::Error, PartialEq)]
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
    /// `[lo, hi)` on periodic ones), no two particles overlapping (minimum image on periodic
    /// axes). The pair check is O(N²) — a fraction of a second for 10⁴ particles, once.
    pub fn validate<D: Dim>(&self, grid: &MacGrid<D>, bcs: &Boundaries) -> Result<ParticlesParams<D>, ParticleConfigError> {
        let samples = self.samples.unwrap_or(super::footprint::DEFAULT_SAMPLES);
        if !(1..=16).contains(&samples) {
            return Err(invalid("particles.samples", "must be in 1..=16"));
        }
        let retraction = self.retraction.unwrap_or(super::default_retraction(D::N));
        if !(0.0..1.0).contains(&retraction) {
            return Err(invalid("particles.retraction", "must be in [0, 1) (cells)"));
        }
        let min_fraction = self.min_fraction.unwrap_or(super::DEFAULT_MIN_FRACTION);
        if !(0.0..1.0).contains(&min_fraction) {
            return Err(invalid("particles.min_fraction", "must be in [0, 1)"));
        }
        let mut particles = Vec::new();
        let mut keys = Vec::new();
        for (i, pc) in self.list.iter().enumerate() {
            let key = format!("particles.list[{i}]");
            let pos = vector::<D>(&format!("{key}.position"), &Some(pc.position.clone()))?;
            let (radius, density, m) = self.resolve::<D>(
                &key,
                Common { radius: pc.radius, density: pc.density, kind: pc.kind, motion: pc.motion.as_ref() },
            )?;
            let mut p = Particle::<D>::new(particles.len(), radius, density, D::from_slice(&pos[..D::N]), m);
            let v = vector::<D>(&format!("{key}.velocity"), &pc.velocity)?;
            p.velocity = D::from_slice(&v[..D::N]);
            p.angular_velocity = D::AngVector::from_xyz(angular::<D>(&format!("{key}.angular_velocity"), &pc.angular_velocity)?);
            particles.push(p);
            keys.push(key);
        }
        if let Some(l) = &self.lattice {
            let key = "particles.lattice";
            let origin = vector::<D>(&format!("{key}.origin"), &Some(l.origin.clone()))?;
            let spacing = vector::<D>(&format!("{key}.spacing"), &Some(l.spacing.clone()))?;
            if l.count.len() != D::N {
                return Err(invalid(format!("{key}.count"), format!("must have {} components, found {}", D::N, l.count.len())));
            }
            let (radius, density, m) = self.resolve::<D>(
                key,
                Common { radius: l.radius, density: l.density, kind: l.kind, motion: l.motion.as_ref() },
            )?;
            let mut count = [1usize; 3];
            count[..D::N].copy_from_slice(&l.count);
            if count.iter().product::<usize>() == 0 {
                return Err(invalid(format!("{key}.count"), "must be >= 1 along every axis"));
            }
            let mut n = 0;
            for k in 0..count[2] {
                for j in 0..count[1] {
                    for i in 0..count[0] {
                        let ijk = [i, j, k];
                        let pos: Vec<f64> = (0..D::N).map(|a| origin[a] + spacing[a] * ijk[a] as f64).collect();
                        particles.push(Particle::<D>::new(particles.len(), radius, density, D::from_slice(&pos), m.clone()));
                        keys.push(format!("{key}[{n}]"));
                        n += 1;
                    }
                }
            }
        }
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
            let frame = dem_collisions::read_dump(std::path::Path::new(&b.file))
                .map_err(|e| invalid(format!("{key}.file"), format!("cannot read the packing: {e}")))?;
            if frame.atoms.is_empty() {
                return Err(invalid(format!("{key}.file"), format!("{}: the packing has no particles", b.file)));
            }
            let (_, density, m) = self.resolve::<D>(
                key,
                Common { radius: Some(b.radius.unwrap_or(frame.atoms[0].radius * scale)), density: b.density, kind: b.kind, motion: None },
            )?;
            if let Some(r) = b.radius
                && !(r.is_finite() && r > 0.0)
            {
                return Err(invalid(format!("{key}.radius"), format!("must be > 0, got {r}")));
            }
            for a in &frame.atoms {
                let r = b.radius.unwrap_or(a.radius * scale);
                if !(r.is_finite() && r > 0.0) {
                    return Err(invalid(format!("{key}.file"), format!("{}: atom id {} has radius {}", b.file, a.id, a.radius)));
                }
                let pos: Vec<f64> = (0..D::N).map(|d| a.x[d] * scale + offset[d]).collect();
                let mut p = Particle::<D>::new(particles.len(), r, density, D::from_slice(&pos), m.clone());
                p.velocity = D::from_slice(&(0..D::N).map(|d| a.v[d] * scale).collect::<Vec<_>>());
                particles.push(p);
                keys.push(format!("{key}[atom id {}]", a.id));
            }
        }
        let tol = self.overlap_tolerance.unwrap_or(if self.bed.is_some() { 0.02 } else { 0.0 });
        if !(tol.is_finite() && (0.0..0.5).contains(&tol)) {
            return Err(invalid("particles.overlap_tolerance", format!("must be in [0, 0.5), got {tol}")));
        }
        // Inside the box.
        for (p, key) in particles.iter().zip(&keys) {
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
                        id: p.id,
                        message: format!(
                            "{ax} = {x} with radius {} but the box spans [{lo}, {hi}] along {ax}{}",
                            p.radius,
                            if bcs.is_periodic(a) { " (periodic: the centre must lie in [lo, hi))" } else { "" }
                        ),
                    });
                }
            }
        }
        // Pairwise overlap.
        for i in 0..particles.len() {
            for j in i + 1..particles.len() {
                let (pa, pb) = (&particles[i], &particles[j]);
                let mut d2 = 0.0;
                for a in 0..D::N {
                    let mut d = pb.position[a] - pa.position[a];
                    if bcs.is_periodic(a) {
                        let l = grid.length(a);
                        d -= l * (d / l).round();
                    }
                    d2 += d * d;
                }
                let sum = pa.radius + pb.radius;
                let allowed = sum - tol * pa.radius.min(pb.radius);
                if d2 < allowed * allowed {
                    return Err(ParticleConfigError::Overlap {
                        key_a: keys[i].clone(),
                        id_a: i,
                        key_b: keys[j].clone(),
                        id_b: j,
                        distance: d2.sqrt(),
                        sum,
                    });
                }
            }
        }
        Ok(ParticlesParams { particles, samples, retraction, min_fraction, boundary: self.boundary.unwrap_or_default(), keys })
    }
}

impl<D: Dim> ParticleSystem<D> {
    /// Build the system from validated parameters.
    pub fn from_params(params: ParticlesParams<D>) -> Self {
        let mut s = Self::new(params.particles);
        s.samples = params.samples;
        s.retraction = params.retraction;
        s.min_fraction = params.min_fraction;
        s.boundary = params.boundary;
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_collisions::{D2, D3};

    fn grid<D: Dim>() -> MacGrid<D> {
        MacGrid::<D>::new(&[10, 10, 10], 0.1, &[0.0, 0.0, 0.0])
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
        let p = cfg.validate::<D>(&grid::<D>(), &Boundaries::closed()).unwrap();
        assert_eq!(p.particles.len(), 2);
        assert!(matches!(p.particles[1].motion, Motion::Prescribed(_)));

        // A negative radius names its key.
        let mut bad = cfg.clone();
        bad.list[1].radius = Some(-1.0);
        let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed()).unwrap_err();
        assert_eq!(e.to_string(), "particles.list[1].radius must be > 0");
        // Overlap names both.
        let mut bad = cfg.clone();
        bad.list[1].position = vec![0.35; D::N];
        let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed()).unwrap_err().to_string();
        assert!(e.contains("particles.list[0]") && e.contains("particles.list[1]") && e.contains("overlap"), "{e}");
        // Outside the box.
        let mut bad = cfg.clone();
        bad.list[0].position = vec![0.05; D::N];
        let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed()).unwrap_err().to_string();
        assert!(e.contains("particles.list[0]") && e.contains("not inside the box"), "{e}");
        // ...which is fine on a periodic box.
        bad.validate::<D>(&grid::<D>(), &Boundaries::periodic()).unwrap();
        // Wrong component count.
        let mut bad = cfg.clone();
        bad.list[0].position = vec![0.5; 4];
        let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed()).unwrap_err().to_string();
        assert!(e.starts_with("particles.list[0].position must have"), "{e}");
        // Prescribed without motion.
        let mut bad = cfg.clone();
        bad.list[1].motion = None;
        let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed()).unwrap_err().to_string();
        assert_eq!(e, "particles.list[1].motion is required when kind = \"prescribed\"");
        // Footprint keys: defaults, a value, and out-of-range values naming the key.
        assert_eq!((p.retraction, p.min_fraction), (super::super::default_retraction(D::N), super::super::DEFAULT_MIN_FRACTION));
        let mut set = cfg.clone();
        set.retraction = Some(0.1);
        set.min_fraction = Some(0.2);
        let sys = ParticleSystem::from_params(set.validate::<D>(&grid::<D>(), &Boundaries::closed()).unwrap());
        assert_eq!((sys.retraction, sys.min_fraction), (0.1, 0.2));
        let bad_values = [(-0.1, 0.05, "particles.retraction"), (1.0, 0.05, "particles.retraction"), (f64::NAN, 0.05, "particles.retraction")];
        for (r, m, key) in bad_values.into_iter().chain([(0.1, 1.0, "particles.min_fraction"), (0.1, -1e-3, "particles.min_fraction")]) {
            let mut bad = cfg.clone();
            bad.retraction = Some(r);
            bad.min_fraction = Some(m);
            let e = bad.validate::<D>(&grid::<D>(), &Boundaries::closed()).unwrap_err().to_string();
            assert!(e.starts_with(key), "{e}");
        }
        // Surface treatment: default, the other value, and a bad one naming the choices.
        assert_eq!(p.boundary, super::super::SurfaceTreatment::VolumeFraction);
        let c: ParticlesConfig = toml::from_str("boundary = \"interpolated\"").unwrap();
        assert_eq!(c.boundary, Some(super::super::SurfaceTreatment::Interpolated));
        let e = toml::from_str::<ParticlesConfig>("boundary = \"sharp\"").unwrap_err().to_string();
        assert!(e.contains("boundary") && e.contains("volume-fraction") && e.contains("interpolated"), "{e}");
        // Unknown keys are rejected.
        assert!(toml::from_str::<ParticlesConfig>("radius = 1.0\nradiu = 2.0").is_err());
        // Lattice.
        let lat = format!(
            "radius = 0.02\ndensity = 1.0\nkind = \"fixed\"\n[lattice]\norigin = [{}]\nspacing = [{}]\ncount = [{}]\n",
            pos(0.1),
            pos(0.2),
            vec!["4"; D::N].join(", ")
        );
        let cfg: ParticlesConfig = toml::from_str(&lat).unwrap();
        let p = cfg.validate::<D>(&grid::<D>(), &Boundaries::closed()).unwrap();
        assert_eq!(p.particles.len(), 4usize.pow(D::N as u32));
        assert_eq!(p.keys[5], "particles.lattice[5]");
        let sys = ParticleSystem::from_params(p);
        assert!(sys.particles.iter().all(|q| q.motion == Motion::Fixed));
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
