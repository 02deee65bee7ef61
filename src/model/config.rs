//! Building a model: the variant, every parameter, and the §4.3.1.5 tuning at construction.

use crate::error::ModelError;
use crate::model::Body;
use crate::model::Model;
use crate::muscle::ForceLength;
use crate::muscle::MuscleTendonUnit;
use crate::muscle::{tune_foot_angle, MuscleGeometry};
use crate::params::{BodyParams, MuscleParams};

/// Which muscles the model has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// Soleus only: 4 states (θ, θ̇, l_SOL, a_SOL), the thesis's single-muscle case.
    Sol,
    /// Medial gastrocnemius only: 4 states (θ, θ̇, l_MG, a_MG).
    Mg,
    /// Both: 6 states (θ, θ̇, l_MG, l_SOL, a_MG, a_SOL).
    MgSol,
}

impl Variant {
    pub fn by_name(name: &str) -> Result<Self, ModelError> {
        match name {
            "SOL" => Ok(Variant::Sol),
            "MG" => Ok(Variant::Mg),
            "MG+SOL" => Ok(Variant::MgSol),
            _ => Err(ModelError::Parameter(format!(
                "variant = {name:?} is not one of \"SOL\", \"MG\", \"MG+SOL\""
            ))),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Variant::Sol => "SOL",
            Variant::Mg => "MG",
            Variant::MgSol => "MG+SOL",
        }
    }

    /// Muscle prefixes in state order.
    pub fn muscles(&self) -> &'static [&'static str] {
        match self {
            Variant::Sol => &["sol"],
            Variant::Mg => &["mg"],
            Variant::MgSol => &["mg", "sol"],
        }
    }

    /// Names of the state components in order: `theta`, `omega`, then `l_<muscle>` and
    /// `a_<muscle>` for each muscle (the layout of [`crate::model`]).
    pub fn state_names(&self) -> Vec<String> {
        let mut names = vec!["theta".to_string(), "omega".to_string()];
        names.extend(self.muscles().iter().map(|m| format!("l_{m}")));
        names.extend(self.muscles().iter().map(|m| format!("a_{m}")));
        names
    }
}

/// All parameters of a model, before tuning.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelConfig {
    pub variant: Variant,
    pub body: BodyParams,
    pub mg: MuscleParams,
    pub sol: MuscleParams,
    /// Active force-length curve of each muscle (default: the asymmetric Gaussian, eq. 3.7).
    pub mg_force_length: ForceLength,
    pub sol_force_length: ForceLength,
    /// Tune φ from the MG rest condition (§4.3.1.5). Cleared when `foot_angle` is set.
    pub tune_foot_angle: bool,
    /// Tune the SOL's l_t0 with that φ (§4.3.1.5). Cleared when `sol_lt0` is set.
    pub tune_sol_tendon: bool,
}

impl ModelConfig {
    pub fn new(variant: Variant) -> Self {
        ModelConfig {
            variant,
            body: BodyParams::default(),
            mg: MuscleParams::medial_gastrocnemius(),
            sol: MuscleParams::soleus(),
            mg_force_length: ForceLength::default(),
            sol_force_length: ForceLength::default(),
            tune_foot_angle: true,
            tune_sol_tendon: true,
        }
    }

    /// Set one parameter by name: a body parameter (`mass`, `fiber_damping`, ...) or a muscle
    /// parameter with its muscle's prefix (`mg_fm0`, `sol_vmax`, ...).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        if self.body.set(name, value)? {
            if name == "foot_angle" {
                self.tune_foot_angle = false;
            }
            return Ok(());
        }
        let found = if let Some(rest) = name.strip_prefix("mg_") {
            self.mg.set(rest, value)?
        } else if let Some(rest) = name.strip_prefix("sol_") {
            let found = self.sol.set(rest, value)?;
            if rest == "lt0" {
                self.tune_sol_tendon = false;
            }
            found
        } else {
            false
        };
        if found {
            Ok(())
        } else {
            Err(ModelError::Parameter(format!(
                "unknown parameter {name:?}; see swaygym.parameter_table() for the names"
            )))
        }
    }

    /// Resolve the tuning of §4.3.1.5: returns the config with φ and the SOL's l_t0 filled in.
    pub fn tuned(&self) -> Result<ModelConfig, ModelError> {
        let mut c = self.clone();
        let b = &c.body;
        if b.com_ratio * b.stature <= b.foot_height {
            return Err(ModelError::Parameter(format!(
                "the centre of mass (com_ratio × stature = {} m) must lie above the ankle \
                 (foot_height = {} m)",
                b.com_ratio * b.stature,
                b.foot_height
            )));
        }
        for (name, m) in [("mg", &c.mg), ("sol", &c.sol)] {
            if m.alpha0 >= b.max_pennation {
                return Err(ModelError::Parameter(format!(
                    "{name}_alpha0 = {} rad must be below max_pennation = {} rad",
                    m.alpha0, b.max_pennation
                )));
            }
        }
        if c.tune_foot_angle {
            let rest = c.mg.lt0 + c.mg.lm0 * c.mg.alpha0.cos();
            c.body.foot_angle = tune_foot_angle(
                b.insertion_distance,
                c.mg.origin_distance,
                b.origin_offset,
                rest,
            )?;
        }
        if c.tune_sol_tendon {
            let g = c.geometry(&c.sol);
            let lt0 = g.lever(0.0).length - c.sol.lm0 * c.sol.alpha0.cos();
            if lt0 <= 0.0 {
                return Err(ModelError::NoSolution(format!(
                    "SOL tendon-slack tuning (§4.3.1.5) has no solution: l_t0 = {lt0} m"
                )));
            }
            c.sol.lt0 = lt0;
        }
        c.tune_foot_angle = false;
        c.tune_sol_tendon = false;
        Ok(c)
    }

    fn geometry(&self, m: &MuscleParams) -> MuscleGeometry {
        let b = &self.body;
        MuscleGeometry::new(
            b.insertion_distance,
            m.origin_distance,
            b.origin_offset,
            b.foot_angle,
        )
    }

    /// Set the force-length curve of both muscles from one name, or of each from
    /// `[mg, sol]`; an unknown name is an error that lists the valid ones.
    pub fn set_force_length(&mut self, names: &[&str]) -> Result<(), ModelError> {
        let parse = |n: &str| ForceLength::parse(n).map_err(ModelError::Parameter);
        match names {
            [one] => {
                self.mg_force_length = parse(one)?;
                self.sol_force_length = self.mg_force_length;
            }
            [mg, sol] => {
                self.mg_force_length = parse(mg)?;
                self.sol_force_length = parse(sol)?;
            }
            _ => {
                return Err(ModelError::Parameter(format!(
                    "force_length = {names:?}: give one name or an (mg, sol) pair"
                )))
            }
        }
        Ok(())
    }

    /// The force-length curve of muscle `prefix` ("mg" or "sol").
    pub fn force_length(&self, prefix: &str) -> ForceLength {
        if prefix == "sol" {
            self.sol_force_length
        } else {
            self.mg_force_length
        }
    }

    fn unit(&self, prefix: &str) -> MuscleTendonUnit {
        let b = &self.body;
        let m = self.muscle(prefix);
        MuscleTendonUnit::new(
            *m,
            self.geometry(m),
            self.force_length(prefix),
            b.fiber_damping,
            b.max_pennation,
        )
    }

    /// Every parameter of the model by its keyword name (the names [`ModelConfig::set`] takes):
    /// the body's, then each muscle's of the variant with its prefix (`mg_fm0`, `sol_lt0`, ...),
    /// in declaration order. Values are as configured: call it on [`ModelConfig::tuned`] for the
    /// tuned φ and SOL l_t0.
    pub fn params(&self) -> Vec<(String, f64)> {
        let mut out: Vec<(String, f64)> = (self.body.named_values().into_iter())
            .map(|(name, v)| (name.to_string(), v))
            .collect();
        for prefix in self.variant.muscles() {
            let named = self.muscle(prefix).named_values().into_iter();
            out.extend(named.map(|(name, v)| (format!("{prefix}_{name}"), v)));
        }
        out
    }

    pub fn muscle(&self, prefix: &str) -> &MuscleParams {
        if prefix == "sol" {
            &self.sol
        } else {
            &self.mg
        }
    }

    /// A one-muscle model (SOL or MG variant).
    pub fn build_single(&self) -> Result<Model<1, 4>, ModelError> {
        let c = self.tuned()?;
        Ok(Model::new(
            Body::new(&c.body),
            [c.unit(c.variant.muscles()[0])],
        ))
    }

    /// The MG+SOL model.
    pub fn build_pair(&self) -> Result<Model<2, 6>, ModelError> {
        let c = self.tuned()?;
        Ok(Model::new(
            Body::new(&c.body),
            [c.unit("mg"), c.unit("sol")],
        ))
    }
}
