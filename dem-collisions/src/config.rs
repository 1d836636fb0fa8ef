//! Serde configuration of the contact model and of the DEM sub-stepping, validated into
//! [`ContactModel`] and [`SubStepParams`]. Errors name the offending key.
//!
//! A scene's collision table reads, for example (TOML):
//! ```toml
//! [collisions]
//! model = "hertz-mindlin"
//! youngs_modulus = 1e7
//! poisson_ratio = 0.3
//! restitution = 0.3
//! friction = 0.3
//! ```
//! or `model = "short-range"` with `security_zone`, `stiffness` (ε_p), `wall_stiffness` (ε_w),
//! and optionally `damping` (ζ, a normal dashpot inside the zone; default 0),
//! or `model = "spring-dashpot"` with `restitution` and `contact_time`.

use crate::error::ConfigError;
use crate::force::{
    ContactModel, HertzMindlinParams, ShortRangeParams, ShortRangeUnits, ShortRangeWall,
    SpringDashpotParams,
};
use serde::{Deserialize, Serialize};

/// The contact model as read from a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum CollisionsConfig {
    /// Short-range repulsion (Glowinski et al. 2001; Pan et al. 2002).
    ShortRange {
        /// Security zone ρ (length); the seed uses ρ = h_Ω.
        security_zone: f64,
        /// ε_p: particle–particle stiffness parameter (force = (1/ε_p)(…)²).
        stiffness: f64,
        /// ε_w; defaults to ε_p (the seed's ε_p = ε_w).
        #[serde(default)]
        wall_stiffness: Option<f64>,
        /// "force" (default) or "per-unit-mass": what 1/ε(…)² is.
        #[serde(default)]
        units: ShortRangeUnits,
        /// "image" (default: mirror particle, Glowinski et al.) or "distance" (R_j = 0).
        #[serde(default)]
        wall: ShortRangeWall,
        /// Damping ratio ζ of a normal dashpot inside the zone; default 0 (the papers' law).
        #[serde(default)]
        damping: Option<f64>,
    },
    /// Linear spring–dashpot.
    SpringDashpot {
        /// Restitution coefficient e in (0, 1].
        restitution: f64,
        /// Contact duration t_c.
        contact_time: f64,
        /// Coulomb friction μ; default 0 (no tangential force, the closed forms are for the
        /// normal motion only).
        #[serde(default)]
        friction: f64,
        /// k_t/k_n; default 2/7 (equal normal and tangential periods for a solid sphere).
        #[serde(default)]
        kt_ratio: Option<f64>,
    },
    /// Hertz–Mindlin with tangential history (LIGGGHTS `hertz tangential history`).
    HertzMindlin {
        /// Young's modulus Y.
        youngs_modulus: f64,
        /// Poisson ratio ν.
        poisson_ratio: f64,
        /// Coefficient of restitution e.
        restitution: f64,
        /// Coulomb friction coefficient μ.
        friction: f64,
    },
}

impl CollisionsConfig {
    /// Validate into the model. `key` is the table's path for error messages
    /// (e.g. `"collisions"`).
    pub fn validate(&self, key: &str) -> Result<ContactModel, ConfigError> {
        Ok(match *self {
            CollisionsConfig::ShortRange {
                security_zone,
                stiffness,
                wall_stiffness,
                units,
                wall,
                damping,
            } => ContactModel::ShortRange(
                ShortRangeParams::new(
                    security_zone,
                    stiffness,
                    wall_stiffness.unwrap_or(stiffness),
                    units,
                    wall,
                    key,
                )?
                .with_damping(damping.unwrap_or(0.0), key)?,
            ),
            CollisionsConfig::SpringDashpot {
                restitution,
                contact_time,
                friction,
                kt_ratio,
            } => ContactModel::SpringDashpot(SpringDashpotParams::new(
                restitution,
                contact_time,
                friction,
                kt_ratio.unwrap_or(2.0 / 7.0),
                key,
            )?),
            CollisionsConfig::HertzMindlin {
                youngs_modulus,
                poisson_ratio,
                restitution,
                friction,
            } => ContactModel::HertzMindlin(HertzMindlinParams::new(
                youngs_modulus,
                poisson_ratio,
                restitution,
                friction,
                key,
            )?),
        })
    }
}

/// DEM sub-stepping inside a fluid step, as read from a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubStepConfig {
    /// Largest DEM step; a fluid step Δt is split into ⌈Δt/dt⌉ equal DEM steps. Choose it as
    /// a fraction (1/20–1/50) of [`ContactModel::contact_time`].
    pub dt: f64,
    /// Largest allowed overlap / smaller radius before the step fails with
    /// `ExcessiveOverlap`; default 0.25 (Hertz theory is already poor beyond a few per cent,
    /// a quarter radius means the step or the stiffness is wrong).
    #[serde(default)]
    pub max_overlap_ratio: Option<f64>,
    /// How a fully resolved fluid solver (dlm-core) takes the motion the sub-steps produce.
    /// This crate does not read it. Default: by contact model, see [`SubStepCoupling`].
    #[serde(default)]
    pub coupling: Option<SubStepCoupling>,
}

/// What the fluid and its rigid-body multiplier follow after DEM sub-steps have re-integrated
/// the particles of a fluid step (scene key `dem.coupling`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SubStepCoupling {
    /// The re-integrated (actual) motion: the fluid inside each particle and the multiplier
    /// kept for the next step are made consistent with where the contacts let the particle go.
    /// The default for the dissipative models (spring–dashpot, Hertz–Mindlin): a bed resting on
    /// its contacts stays at rest.
    ActualMotion,
    /// The contact-free trial motion of the fluid step's rigid-body solve: the multiplier keeps
    /// what that trial needed, so over a few steps the fluid comes to carry part of a resting
    /// bed's weight. The default for the short-range repulsion, whose contacts have no damping:
    /// with the actual motion a bed on it rings and can blow up.
    TrialMotion,
}

impl SubStepCoupling {
    /// The default for a contact model.
    pub fn default_for(model: &crate::ContactModel) -> Self {
        match model {
            crate::ContactModel::ShortRange(_) => SubStepCoupling::TrialMotion,
            _ => SubStepCoupling::ActualMotion,
        }
    }
}

/// Validated sub-stepping parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct SubStepParams {
    /// Largest DEM step.
    pub dt: f64,
    /// Overlap limit (fraction of the smaller radius).
    pub max_overlap_ratio: f64,
}

impl SubStepConfig {
    /// Validate. `key` prefixes error keys.
    pub fn validate(&self, key: &str) -> Result<SubStepParams, ConfigError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(ConfigError::new(
                format!("{key}.dt"),
                format!("must be > 0, got {}", self.dt),
            ));
        }
        let r = self.max_overlap_ratio.unwrap_or(0.25);
        if !(r.is_finite() && r > 0.0) {
            return Err(ConfigError::new(
                format!("{key}.max_overlap_ratio"),
                format!("must be > 0, got {r}"),
            ));
        }
        Ok(SubStepParams {
            dt: self.dt,
            max_overlap_ratio: r,
        })
    }
}
