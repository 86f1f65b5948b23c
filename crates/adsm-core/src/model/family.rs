//! The models of the family by name (docs/formulation.md §8): the one list a problem's
//! parameters, the command line and Python choose from. A new model is one file
//! implementing [`WalkingModel`] and one variant here.

use super::walking::WalkingModel;
use super::{Adsm, KelvinVoigt, MinimalBiped, Slip};
use crate::error::AdsmError;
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

    /// Its name with the options that change its problem, as the output tables'
    /// `model` column holds it (no commas): `adsm`, `kelvin-voigt`,
    /// `kelvin-voigt contact-rate=free`, `minimal-biped`, `slip l0=1.21`,
    /// `slip l0=1.21 free=k+l0` (L₀ the start where it is free).
    pub fn label(&self) -> String {
        match *self {
            ModelKind::KelvinVoigt {
                contact_rate_free: true,
            } => format!("{} contact-rate=free", self.name()),
            ModelKind::Slip {
                l0,
                free_k,
                free_l0,
            } => {
                let free: Vec<&str> = [(free_k, "k"), (free_l0, "l0")]
                    .iter()
                    .filter_map(|&(f, n)| f.then_some(n))
                    .collect();
                let mut s = format!("{} l0={l0}", self.name());
                if !free.is_empty() {
                    s.push_str(&format!(" free={}", free.join("+")));
                }
                s
            }
            _ => self.name().to_string(),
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

/// The model options a user gives by name (the command line's `--model`,
/// `--contact-rate`, `--l0`, `--free`; Python's `model=` and friends).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelChoice {
    /// Model name (one of [`MODEL_NAMES`]; default `adsm`).
    pub name: Option<String>,
    /// `fixed` (default) or `free`: the Kelvin–Voigt leg's contact rate ṡ₁(0).
    pub contact_rate: Option<String>,
    /// The SLIP's rest length L₀ (m; default L_max).
    pub l0: Option<f64>,
    /// The SLIP's free parameters (`k`, `l0`).
    pub free: Vec<String>,
    /// Whether k was given (refused for the minimal biped).
    pub k_given: bool,
    /// Whether c was given (refused for the minimal biped and the SLIP).
    pub c_given: bool,
}

impl ModelChoice {
    /// The model, or an error naming the option and the model that does not read it.
    pub fn resolve(&self, l_max: f64) -> Result<ModelKind, AdsmError> {
        let name = self.name.as_deref().unwrap_or("adsm");
        let refuse = |flag: &str| {
            Err(AdsmError::Model(format!(
                "{flag} has no meaning for the {name} model"
            )))
        };
        if self.contact_rate.is_some() && name != "kelvin-voigt" {
            return refuse("--contact-rate");
        }
        if self.l0.is_some() && name != "slip" {
            return refuse("--l0");
        }
        if !self.free.is_empty() && name != "slip" {
            return refuse("--free");
        }
        if self.k_given && name == "minimal-biped" {
            return refuse("--k");
        }
        if self.c_given && matches!(name, "minimal-biped" | "slip") {
            return refuse("--c");
        }
        match name {
            "adsm" => Ok(ModelKind::Adsm),
            "kelvin-voigt" => match self.contact_rate.as_deref().unwrap_or("fixed") {
                "fixed" => Ok(ModelKind::KelvinVoigt {
                    contact_rate_free: false,
                }),
                "free" => Ok(ModelKind::KelvinVoigt {
                    contact_rate_free: true,
                }),
                other => Err(AdsmError::Model(format!(
                    "--contact-rate {other}: must be fixed or free"
                ))),
            },
            "minimal-biped" => Ok(ModelKind::MinimalBiped),
            "slip" => {
                let mut free_k = false;
                let mut free_l0 = false;
                for f in &self.free {
                    match f.as_str() {
                        "k" => free_k = true,
                        "l0" => free_l0 = true,
                        other => {
                            return Err(AdsmError::Model(format!(
                                "--free {other}: the slip's free parameters are k and l0"
                            )))
                        }
                    }
                }
                Ok(ModelKind::Slip {
                    l0: self.l0.unwrap_or(l_max),
                    free_k,
                    free_l0,
                })
            }
            other => Err(AdsmError::Model(format!(
                "unknown model {other}: must be one of {}",
                MODEL_NAMES.join(", ")
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tables' model column: the name and the options that change the problem.
    #[test]
    fn a_label_names_the_model_and_its_options() {
        assert_eq!(ModelKind::Adsm.label(), "adsm");
        let kv = |f| ModelKind::KelvinVoigt {
            contact_rate_free: f,
        };
        assert_eq!(kv(false).label(), "kelvin-voigt");
        assert_eq!(kv(true).label(), "kelvin-voigt contact-rate=free");
        let slip = |free_k, free_l0| ModelKind::Slip {
            l0: 1.1,
            free_k,
            free_l0,
        };
        assert_eq!(slip(false, false).label(), "slip l0=1.1");
        assert_eq!(slip(true, false).label(), "slip l0=1.1 free=k");
        assert_eq!(slip(true, true).label(), "slip l0=1.1 free=k+l0");
        assert!(MODEL_NAMES.iter().all(|n| !n.contains(',')));
    }

    #[test]
    fn a_choice_resolves_or_names_the_bad_option() {
        let c = |name: &str| ModelChoice {
            name: Some(name.into()),
            ..Default::default()
        };
        assert_eq!(c("adsm").resolve(1.21).unwrap(), ModelKind::Adsm);
        assert_eq!(
            c("slip").resolve(1.21).unwrap(),
            ModelKind::Slip {
                l0: 1.21,
                free_k: false,
                free_l0: false
            }
        );
        let e = ModelChoice {
            k_given: true,
            ..c("minimal-biped")
        }
        .resolve(1.21)
        .unwrap_err()
        .to_string();
        assert!(e.contains("--k") && e.contains("minimal-biped"), "{e}");
        let e = ModelChoice {
            c_given: true,
            ..c("slip")
        }
        .resolve(1.21)
        .unwrap_err()
        .to_string();
        assert!(e.contains("--c") && e.contains("slip"), "{e}");
        let e = c("walker").resolve(1.21).unwrap_err().to_string();
        assert!(e.contains("walker") && e.contains("kelvin-voigt"), "{e}");
        let e = ModelChoice {
            free: vec!["c".into()],
            ..c("slip")
        }
        .resolve(1.21)
        .unwrap_err()
        .to_string();
        assert!(e.contains("--free c"), "{e}");
    }
}
