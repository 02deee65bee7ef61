//! Model parameters, each with its unit, default and source.
//!
//! Every parameter is declared once, in the tables below, with the unit, the default and where the
//! default comes from. The same tables drive the by-name setters used by the Python bindings and the
//! parameter table in docs/model.md, so there is one place to read and change them.
//!
//! Angles are in radians inside the model; the sources quote degrees, and the defaults are converted
//! where they are declared.

use crate::error::ModelError;

/// Metadata of one parameter: its name, unit, default, source and meaning.
#[derive(Debug, Clone, Copy)]
pub struct ParamInfo {
    pub name: &'static str,
    pub unit: &'static str,
    pub default: f64,
    pub source: &'static str,
    pub doc: &'static str,
    /// Smallest admissible value (exclusive when `strict`), for input validation.
    pub min: f64,
    pub strict: bool,
}

macro_rules! parameter_struct {
    (
        $(#[$smeta:meta])*
        pub struct $name:ident {
            $(
                $(#[doc = $doc:literal])+
                $field:ident : $unit:literal = $default:expr, $source:literal, min $min:expr, $strict:ident;
            )*
        }
    ) => {
        $(#[$smeta])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name {
            $(
                $(#[doc = $doc])+
                #[doc = concat!("\n\nUnit: ", $unit, ". Source: ", $source, ".")]
                pub $field: f64,
            )*
        }

        impl $name {
            /// Name, unit, default and source of every field, in declaration order.
            pub const FIELDS: &'static [ParamInfo] = &[
                $(ParamInfo {
                    name: stringify!($field),
                    unit: $unit,
                    default: $default,
                    source: $source,
                    doc: concat!($($doc),+),
                    min: $min,
                    strict: parameter_struct!(@strict $strict),
                },)*
            ];

            /// Every field's name and value, in declaration order.
            pub fn named_values(&self) -> Vec<(&'static str, f64)> {
                vec![$((stringify!($field), self.$field),)*]
            }

            /// Value of a field by name.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $(stringify!($field) => Some(self.$field),)*
                    _ => None,
                }
            }

            /// Set a field by name, rejecting non-finite and out-of-range values.
            pub fn set(&mut self, name: &str, value: f64) -> Result<bool, ModelError> {
                let Some(info) = Self::FIELDS.iter().find(|f| f.name == name) else {
                    return Ok(false);
                };
                check_value(info, value)?;
                match name {
                    $(stringify!($field) => self.$field = value,)*
                    _ => unreachable!(),
                }
                Ok(true)
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $($field: $default,)* }
            }
        }
    };
    (@strict strict) => { true };
    (@strict inclusive) => { false };
}

fn check_value(info: &ParamInfo, value: f64) -> Result<(), ModelError> {
    let bad = !value.is_finite() || value < info.min || (info.strict && value <= info.min);
    if bad {
        let rel = if info.strict { ">" } else { ">=" };
        return Err(ModelError::Parameter(format!(
            "{} = {value} is not admissible: it must be finite and {rel} {} ({})",
            info.name, info.min, info.unit
        )));
    }
    Ok(())
}

const DEG: f64 = std::f64::consts::PI / 180.0;

parameter_struct! {
    /// Body and foot geometry shared by both muscles (eq. 4.4, eqs. 4.9 and 4.11, Table B.2).
    pub struct BodyParams {
        /// Body mass m.
        mass: "kg" = 69.0, "Table B.2; §5.1.5 (Churchill et al. 1978)", min 0.0, strict;
        /// Stature (body height) h_s; the centre of mass is at `com_ratio` × stature above the floor.
        stature: "m" = 1.74, "Table B.2 (h); §5.1.5", min 0.0, strict;
        /// Height of the centre of mass above the floor as a fraction of stature.
        com_ratio: "1" = 0.6, "§5.1.5 (Churchill et al. 1978; range 0.55-0.60)", min 0.0, strict;
        /// Height e of the ankle joint (feet height) above the floor.
        foot_height: "m" = 0.11, "Table B.2 (e)", min 0.0, inclusive;
        /// Moment of inertia I_zz of the body about its centre of mass.
        inertia_zz: "kg m^2" = 3.0, "Table B.2", min 0.0, inclusive;
        /// Gravitational acceleration g.
        gravity: "m/s^2" = 9.81, "Table B.2", min 0.0, inclusive;
        /// Share of the body carried by the modelled leg: the ½ of eq. 4.4 (two legs).
        leg_share: "1" = 0.5, "eq. 4.4 (I_a = ½(m L² + I_zz), ḡ = ½ m g L)", min 0.0, strict;
        /// Distance d_0 from the Achilles tendon insertion T to the ankle joint A.
        insertion_distance: "m" = 0.047, "§4.3.1.5 (Frigo et al. 1996); Table B.2's 0.051 does not reproduce Tables 5.1-5.2", min 0.0, strict;
        /// Distance b from each muscle's origin O_i to the shank axis (b_1 = b_2).
        origin_offset: "m" = 0.031, "§4.3.1.5 (Frigo et al. 1996, Ganguly 2014)", min 0.0, inclusive;
        /// Foot angle φ between d_0 and the shank axis. Tuned (§4.3.1.5) unless set explicitly.
        foot_angle: "rad" = 153.57 * DEG, "tuned at construction as §4.3.1.5 (≈153.6°); thesis quotes 151.70° with d_0 = 0.051", min 0.0, strict;
        /// Largest pennation angle α; cos α is held at cos(max_pennation) below the matching fibre length.
        max_pennation: "rad" = 80.0 * DEG, "numerical safeguard so that cos α never reaches 0 (eq. 4.8)", min 0.0, strict;
        /// Fibre damping β (Millard et al. 2013 damped equilibrium): adds β·v/v_max to the fibre force.
        fiber_damping: "1" = 0.1, "Millard et al. (2013); 0 allowed where the balance is well posed", min 0.0, inclusive;
    }
}

parameter_struct! {
    /// One Hill-type muscle-tendon unit (Tables B.3, B.4; Thelen 2003).
    pub struct MuscleParams {
        /// Maximum isometric force f_m0.
        fm0: "N" = 1115.0, "Table B.3/B.4 (Delp 1990)", min 0.0, strict;
        /// Optimal fibre length l_m0.
        lm0: "m" = 0.045, "Table B.3/B.4 (Delp 1990)", min 0.0, strict;
        /// Tendon slack length l_t0. The SOL's is tuned at construction (§4.3.1.5) unless set.
        lt0: "m" = 0.408, "Table B.3 (Delp 1990); SOL tuned, ≈0.283 (Table B.4 quotes 0.28)", min 0.0, strict;
        /// Pennation angle α_0 at optimal fibre length.
        alpha0: "rad" = 17.0 * DEG, "Table B.3/B.4 (Delp 1990)", min 0.0, inclusive;
        /// Maximum shortening velocity l̇_max, in optimal fibre lengths per second.
        vmax: "l_m0/s" = 10.0, "Table B.3 (MG 10), Table B.4 (SOL 2); Thelen (2003) uses 10", min 0.0, strict;
        /// Force-velocity shape factor a_f (eq. 4.12).
        af: "1" = 0.25, "Table B.3/B.4 (Thelen 2003)", min 0.0, strict;
        /// Maximum normalised force when lengthening, f̄_l (eq. 4.12).
        flen: "1" = 1.4, "Table B.3/B.4 (Thelen 2003)", min 1.0, strict;
        /// Passive force exponential shape factor k_pf (eq. 4.13).
        kpf: "1" = 5.0, "Table B.3/B.4 (Thelen 2003)", min 0.0, strict;
        /// Passive fibre strain at maximum isometric force ε_m (eq. 4.13).
        eps_m: "1" = 0.6, "Table B.3/B.4 (Thelen 2003)", min 0.0, strict;
        /// Tendon toe-region exponential shape factor k_t (eq. 4.7).
        kt: "1" = 3.0, "Table B.3/B.4 (Thelen 2003)", min 0.0, strict;
        /// Normalised tendon force f̄_t at the end of the toe region (eq. 4.7).
        ft_toe: "1" = 0.333, "Table B.3/B.4 (Thelen 2003)", min 0.0, strict;
        /// Tendon strain ε_0 at maximum isometric force.
        eps0: "1" = 0.033, "Table B.3/B.4 (Thelen 2003); Zajac (1989) range 0.02-0.09", min 0.0, strict;
        /// Toe-region end strain ε_t as a fraction of ε_0 (ε_t = 0.609 ε_0).
        toe_ratio: "1" = 0.609, "Table B.3/B.4 (Thelen 2003)", min 0.0, strict;
        /// Linear tendon stiffness k_1 times ε_0 (k_1 = 1.712/ε_0).
        k_lin: "1" = 1.712, "Table B.3/B.4 (Thelen 2003)", min 0.0, strict;
        /// Activation time constant τ_a (eq. 4.15).
        tau_a: "s" = 0.01, "Table B.3 (MG 0.01), Table B.4 (SOL 0.02)", min 0.0, strict;
        /// Deactivation time constant τ_d (eq. 4.15).
        tau_d: "s" = 0.03, "Table B.3 (MG 0.03), Table B.4 (SOL 0.05)", min 0.0, strict;
        /// Distance d_i = l_i from the ankle joint A to the muscle origin (Table B.2 lists d_i = l_i).
        origin_distance: "m" = 0.41, "Table B.2 (MG 0.41, SOL 0.27)", min 0.0, strict;
    }
}

impl MuscleParams {
    /// Medial gastrocnemius, Table B.3.
    pub fn medial_gastrocnemius() -> Self {
        Self::default()
    }

    /// Soleus, Table B.4. `lt0` here is Table B.4's value; a model tunes it at construction.
    pub fn soleus() -> Self {
        Self {
            fm0: 2830.0,
            lm0: 0.030,
            lt0: 0.28,
            alpha0: 25.0 * DEG,
            vmax: 2.0,
            tau_a: 0.02,
            tau_d: 0.05,
            origin_distance: 0.27,
            ..Self::default()
        }
    }
}
