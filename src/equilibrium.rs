//! Equilibria f(0, ȳ, ū) = 0 of the model.
//!
//! - One muscle (eqs. 5.6-5.7): given the activation ū, θ̄ and l̄_m solve
//!   0 = −ḡ sin θ̄ + f_t r and 0 = f_t − f_m(l̄_m, 0, ū).
//! - Two muscles (eqs. 5.14-5.16): given ū_MG and the equal-relative-length assumption of eq. 5.17
//!   (l̄_SOL = (l_m0,SOL/l_m0,MG) l̄_MG), solve θ̄, l̄_MG and ū_SOL. Given both activations instead,
//!   solve θ̄, l̄_MG, l̄_SOL without eq. 5.17.
//!
//! Each is solved by Newton continuation from the rest posture (θ = 0, l_m = l_m0, a = 0), so the
//! branch found is the one connected to upright stance.

use nalgebra::{Matrix2, Matrix3, SVector, Vector2, Vector3, Vector4, Vector6};

use crate::error::ModelError;
use crate::model::Model;
use crate::newton;

/// An equilibrium: state, the excitation that holds it (u = a), and the ankle torque (N m).
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium<const M: usize, const N: usize> {
    pub state: SVector<f64, N>,
    pub excitation: SVector<f64, M>,
    pub torque: f64,
}

const CONTINUATION_STEPS: usize = 20;

fn check_activation(name: &str, a: f64) -> Result<(), ModelError> {
    if !(0.0..=1.0).contains(&a) {
        return Err(ModelError::Input(format!(
            "{name} = {a} is outside the admissible activation range [0, 1]"
        )));
    }
    Ok(())
}

impl Model<1, 4> {
    /// eqs. 5.6-5.7 at activation `a`.
    pub fn equilibrium(&self, a: f64) -> Result<Equilibrium<1, 4>, ModelError> {
        check_activation("activation", a)?;
        let unit = &self.units[0];
        let gbar = self.body.gbar;
        let lm0 = unit.p.lm0;
        let mut x = Vector2::new(0.0, lm0);
        let scale = Vector2::new(1.0, lm0);
        for step in 1..=CONTINUATION_STEPS {
            let ak = a * step as f64 / CONTINUATION_STEPS as f64;
            x = newton::solve(x, scale, 1e-13, 100, |x| {
                let e = unit.eval(x[0], x[1], 0.0, ak);
                (
                    Vector2::new(-gbar * x[0].sin() + e.torque, e.residual),
                    Matrix2::new(
                        -gbar * x[0].cos() + e.dtorque_dtheta,
                        e.dtorque_dl,
                        e.dr_dtheta,
                        e.dr_dl,
                    ),
                )
            })
            .ok_or_else(|| {
                ModelError::NoSolution(format!(
                    "no equilibrium (eqs. 5.6-5.7) found at activation {ak}"
                ))
            })?;
        }
        let state = Vector4::new(x[0], 0.0, x[1], a);
        Ok(Equilibrium {
            torque: self.ankle_torque(&state),
            state,
            excitation: SVector::<f64, 1>::new(a),
        })
    }
}

impl Model<2, 6> {
    /// eqs. 5.14-5.17: equilibrium at MG activation `a_mg` with equal relative fibre lengths.
    pub fn equilibrium(&self, a_mg: f64) -> Result<Equilibrium<2, 6>, ModelError> {
        check_activation("a_mg", a_mg)?;
        let [mg, sol] = &self.units;
        let gbar = self.body.gbar;
        let rho = sol.p.lm0 / mg.p.lm0; // eq. 5.17
        let mut x = Vector3::new(0.0, mg.p.lm0, 0.0);
        let scale = Vector3::new(1.0, mg.p.lm0, 1.0);
        for step in 1..=CONTINUATION_STEPS {
            let ak = a_mg * step as f64 / CONTINUATION_STEPS as f64;
            x = newton::solve(x, scale, 1e-13, 100, |x| {
                let e1 = mg.eval(x[0], x[1], 0.0, ak);
                let e2 = sol.eval(x[0], rho * x[1], 0.0, x[2]);
                (
                    Vector3::new(
                        -gbar * x[0].sin() + e1.torque + e2.torque,
                        e1.residual,
                        e2.residual,
                    ),
                    Matrix3::new(
                        -gbar * x[0].cos() + e1.dtorque_dtheta + e2.dtorque_dtheta,
                        e1.dtorque_dl + rho * e2.dtorque_dl,
                        0.0,
                        e1.dr_dtheta,
                        e1.dr_dl,
                        0.0,
                        e2.dr_dtheta,
                        rho * e2.dr_dl,
                        e2.dr_da,
                    ),
                )
            })
            .ok_or_else(|| {
                ModelError::NoSolution(format!(
                    "no equilibrium (eqs. 5.14-5.17) found at a_mg = {ak}"
                ))
            })?;
        }
        if !(0.0..=1.0).contains(&x[2]) {
            return Err(ModelError::NoSolution(format!(
                "the equilibrium at a_mg = {a_mg} with equal relative lengths (eq. 5.17) needs \
                 a_sol = {:.4}, outside [0, 1]; use equilibrium_activations(a_mg, a_sol) instead",
                x[2]
            )));
        }
        let state = Vector6::new(x[0], 0.0, x[1], rho * x[1], a_mg, x[2]);
        Ok(Equilibrium {
            torque: self.ankle_torque(&state),
            state,
            excitation: SVector::<f64, 2>::new(a_mg, x[2]),
        })
    }

    /// eqs. 5.14-5.16 with both activations given (no eq. 5.17), as in Table 5.2's last rows.
    pub fn equilibrium_activations(
        &self,
        a_mg: f64,
        a_sol: f64,
    ) -> Result<Equilibrium<2, 6>, ModelError> {
        check_activation("a_mg", a_mg)?;
        check_activation("a_sol", a_sol)?;
        let [mg, sol] = &self.units;
        let gbar = self.body.gbar;
        let mut x = Vector3::new(0.0, mg.p.lm0, sol.p.lm0);
        let scale = Vector3::new(1.0, mg.p.lm0, sol.p.lm0);
        for step in 1..=CONTINUATION_STEPS {
            let t = step as f64 / CONTINUATION_STEPS as f64;
            let (a1, a2) = (a_mg * t, a_sol * t);
            x = newton::solve(x, scale, 1e-13, 100, |x| {
                let e1 = mg.eval(x[0], x[1], 0.0, a1);
                let e2 = sol.eval(x[0], x[2], 0.0, a2);
                (
                    Vector3::new(
                        -gbar * x[0].sin() + e1.torque + e2.torque,
                        e1.residual,
                        e2.residual,
                    ),
                    Matrix3::new(
                        -gbar * x[0].cos() + e1.dtorque_dtheta + e2.dtorque_dtheta,
                        e1.dtorque_dl,
                        e2.dtorque_dl,
                        e1.dr_dtheta,
                        e1.dr_dl,
                        0.0,
                        e2.dr_dtheta,
                        0.0,
                        e2.dr_dl,
                    ),
                )
            })
            .ok_or_else(|| {
                ModelError::NoSolution(format!(
                    "no equilibrium (eqs. 5.14-5.16) found at a_mg = {a1}, a_sol = {a2}"
                ))
            })?;
        }
        let state = Vector6::new(x[0], 0.0, x[1], x[2], a_mg, a_sol);
        Ok(Equilibrium {
            torque: self.ankle_torque(&state),
            state,
            excitation: SVector::<f64, 2>::new(a_mg, a_sol),
        })
    }
}
