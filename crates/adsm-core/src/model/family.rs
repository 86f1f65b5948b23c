//! The models of the family by name (docs/formulation.md §8): the one list a problem's
//! parameters, the command line and Python choose from. A new model is one file
//! implementing [`WalkingModel`] and one variant here.

use super::walking::WalkingModel;
use super::{Adsm, KelvinVoigt, MinimalBiped, Slip};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Which walking model a problem solves (default: the paper's ADSM).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "name", rename_all = "kebab-case")]
pub enum ModelKind {
    /// The paper's actuated dissipative spring-mass model (Hunt–Crossley leg).
    #[default]
    Adsm,
    /// A Kelvin–Voigt leg, F = −(k·s + c·ṡ), in series with the actuator.
    KelvinVoigt {
        /// ṡ₁(0) free with F₁(0) = −c·ṡ₁(0) ≥ 0 (a force jump at heel strike).
        #[serde(default)]
        contact_rate_free: bool,
    },
    /// Rigid telescoping legs with node-valued leg forces (no k, no c).
    MinimalBiped,
    /// The passive spring-loaded inverted pendulum (c = 0, the actuator held at L₀).
    Slip {
        /// Rest length L₀ (m; the start where it is free).
        l0: f64,
        /// k chosen by the optimizer (within `FREE_K_RANGE`; the problem's k is the start).
        #[serde(default)]
        free_k: bool,
        /// L₀ chosen by the optimizer (within [0.5 m, L_max]).
        #[serde(default)]
        free_l0: bool,
    },
}

/// The models' names, as the command line spells them.
pub const MODEL_NAMES: [&str; 4] = ["adsm", "kelvin-voigt", "minimal-biped", "slip"];

impl ModelKind {
    /// The model's equations.
    pub fn walking(&self) -> Arc<dyn WalkingModel> {
        match *self {
            ModelKind::Adsm => Arc::new(Adsm),
            ModelKind::KelvinVoigt { contact_rate_free } => {
                Arc::new(KelvinVoigt { contact_rate_free })
            }
            ModelKind::MinimalBiped => Arc::new(MinimalBiped),
            ModelKind::Slip {
                l0,
                free_k,
                free_l0,
            } => Arc::new(Slip {
                l0,
                free_k,
                free_l0,
            }),
        }
    }

    /// Its name (one of [`MODEL_NAMES`]).
    pub fn name(&self) -> &'static str {
        match self {
            ModelKind::Adsm => MODEL_NAMES[0],
            ModelKind::KelvinVoigt { .. } => MODEL_NAMES[1],
            ModelKind::MinimalBiped => MODEL_NAMES[2],
            ModelKind::Slip { .. } => MODEL_NAMES[3],
        }
    }

    /// Whether the model reads the stiffness k and the damping c.
    pub fn uses(&self) -> (bool, bool) {
        match self {
            ModelKind::Adsm | ModelKind::KelvinVoigt { .. } => (true, true),
            ModelKind::MinimalBiped => (false, false),
            ModelKind::Slip { .. } => (true, false),
        }
    }

    /// Whether it is the paper's model.
    pub fn is_adsm(&self) -> bool {
        matches!(self, ModelKind::Adsm)
    }
}
