//! Equilibria F(0, ȳ, ū) = 0 of the model (Mohammed (2017), §5.1-5.2).
//!
//! - One muscle (eqs. 5.6-5.7): given the activation ū, θ̄ and l̄_m solve
//!   0 = −ḡ sin θ̄ + f_t r and 0 = f_t − f_m(l̄_m, 0, ū).
//! - Two muscles (eqs. 5.14-5.16): given ū_MG and the equal-relative-length assumption of eq. 5.17
//!   (l̄_SOL = (l_m0,SOL/l_m0,MG) l̄_MG), solve θ̄, l̄_MG and ū_SOL. Given both activations instead,
//!   solve θ̄, l̄_MG, l̄_SOL without eq. 5.17.
//!
//! All three are one static problem, [`Model::solve_static`]: the rows θ̇ and l_m of the residual
//! at rate 0 (`Model::residual_jacobian_at`, u = a), in unknowns x that the caller maps onto the
//! state. Each is solved by Newton continuation from the rest posture (θ = 0, l_m = l_m0, a = 0),
//! so the branch found is the one connected to upright stance.

use nalgebra::{Const, DimMin, SMatrix, SVector, Vector2, Vector3, Vector4, Vector6};

use crate::error::ModelError;
use crate::model::{fiber, Model, OMEGA, THETA};
use crate::muscle::Branch;
use crate::solve::newton;

/// An equilibrium: state, the excitation that holds it (u = a), and the ankle torque (N m).
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium<const M: usize, const N: usize> {
    pub state: SVector<f64, N>,
    pub excitation: SVector<f64, M>,
    pub torque: f64,
}

/// Continuation steps from rest to the requested activations.
const CONTINUATION_STEPS: usize = 20;
/// Newton's tolerance on the scaled step and its iteration limit, per continuation step.
const NEWTON_TOL: f64 = 1e-13;
const NEWTON_ITERATIONS: usize = 100;

fn check_activation(name: &str, a: f64) -> Result<(), ModelError> {
    if !(0.0..=1.0).contains(&a) {
        return Err(ModelError::Input(format!(
            "{name} = {a} is outside the admissible activation range [0, 1]"
        )));
    }
    Ok(())
}

/// A static problem in K = 1 + M unknowns x: the state y(x) at continuation step `step` of
/// [`CONTINUATION_STEPS`] (its activations are the excitation), and ∂y/∂x, constant.
pub struct StaticProblem<F, const N: usize, const K: usize> {
    /// The unknowns at rest, where continuation starts.
    pub start: SVector<f64, K>,
    /// Newton's scale of each unknown.
    pub scale: SVector<f64, K>,
    /// y(x, step).
    pub state: F,
    /// ∂y/∂x.
    pub dstate: SMatrix<f64, N, K>,
}

impl<const M: usize, const N: usize> Model<M, N> {
    /// The rows θ̇ and l_m,i of F(0, y, a) and their derivatives by x through `dstate`.
    ///
    /// The torque row is summed gravity first, −ḡ sin θ + Σ_i f_m0,i f_t,i r_i, in the order the
    /// equilibria have always been computed; `residual_jacobian` sums the muscle torques first,
    /// which for two muscles differs in the last bit and would move the equilibria by an ulp.
    fn static_rows<const K: usize>(
        &self,
        y: &SVector<f64, N>,
        dstate: &SMatrix<f64, N, K>,
    ) -> (SVector<f64, K>, SMatrix<f64, K, K>) {
        let zero = SVector::<f64, N>::zeros();
        let a = SVector::<f64, M>::from_fn(|i, _| y[crate::model::act::<M>(i)]);
        let ev = self.units_at(&zero, y);
        let mut r = self.residual_jacobian_at(&ev, &zero, y, &a, 0.0, Branch::Auto);
        let (s, c) = y[THETA].sin_cos();
        let gbar = self.body.gbar;
        r.f[OMEGA] = ev.iter().fold(-gbar * s, |t, e| t + e.torque);
        r.f_y[(OMEGA, THETA)] = ev.iter().fold(-gbar * c, |t, e| t + e.dtorque_dtheta);
        let rows: [usize; K] =
            std::array::from_fn(|i| if i == 0 { OMEGA } else { fiber::<M>(i - 1) });
        let g = SVector::<f64, K>::from_fn(|i, _| r.f[rows[i]]);
        // J = (∂F/∂y) (∂y/∂x), skipping the structural zeros of ∂y/∂x.
        let j = SMatrix::<f64, K, K>::from_fn(|i, col| {
            let mut sum = 0.0;
            for kk in 0..N {
                let d = dstate[(kk, col)];
                if d != 0.0 {
                    sum += r.f_y[(rows[i], kk)] * d;
                }
            }
            sum
        });
        (g, j)
    }

    /// Solve a static problem by continuation over [`CONTINUATION_STEPS`] steps and Newton
    /// (`newton::solve`) at each; `what(step)` names the failing step's activations.
    pub fn solve_static<F, const K: usize>(
        &self,
        problem: &StaticProblem<F, N, K>,
        what: impl Fn(usize) -> String,
    ) -> Result<SVector<f64, K>, ModelError>
    where
        F: Fn(&SVector<f64, K>, usize) -> SVector<f64, N>,
        Const<K>: DimMin<Const<K>, Output = Const<K>>,
    {
        let mut x = problem.start;
        for step in 1..=CONTINUATION_STEPS {
            x = newton::solve(x, problem.scale, NEWTON_TOL, NEWTON_ITERATIONS, |x| {
                self.static_rows(&(problem.state)(x, step), &problem.dstate)
            })
            .ok_or_else(|| ModelError::NoSolution(what(step)))?;
        }
        Ok(x)
    }

    fn at_rest(&self, state: SVector<f64, N>, excitation: SVector<f64, M>) -> Equilibrium<M, N> {
        Equilibrium {
            torque: self.ankle_torque(&state),
            state,
            excitation,
        }
    }
}

/// The fraction `step / CONTINUATION_STEPS` of `a`, as (a · step) / steps.
fn ramp(a: f64, step: usize) -> f64 {
    a * step as f64 / CONTINUATION_STEPS as f64
}

impl Model<1, 4> {
    /// eqs. 5.6-5.7 at activation `a`: unknowns (θ, l_m).
    pub fn equilibrium(&self, a: f64) -> Result<Equilibrium<1, 4>, ModelError> {
        check_activation("activation", a)?;
        let lm0 = self.units[0].p.lm0;
        let mut dstate = SMatrix::<f64, 4, 2>::zeros();
        dstate[(THETA, 0)] = 1.0;
        dstate[(fiber::<1>(0), 1)] = 1.0;
        let problem = StaticProblem {
            start: Vector2::new(0.0, lm0),
            scale: Vector2::new(1.0, lm0),
            state: |x: &Vector2<f64>, step| Vector4::new(x[0], 0.0, x[1], ramp(a, step)),
            dstate,
        };
        let x = self.solve_static(&problem, |step| {
            format!(
                "no equilibrium (eqs. 5.6-5.7) found at activation {}",
                ramp(a, step)
            )
        })?;
        Ok(self.at_rest(Vector4::new(x[0], 0.0, x[1], a), SVector::<f64, 1>::new(a)))
    }
}

impl Model<2, 6> {
    /// eqs. 5.14-5.17: equilibrium at MG activation `a_mg` with equal relative fibre lengths;
    /// unknowns (θ, l_MG, a_SOL).
    pub fn equilibrium(&self, a_mg: f64) -> Result<Equilibrium<2, 6>, ModelError> {
        check_activation("a_mg", a_mg)?;
        let [mg, sol] = &self.units;
        let rho = sol.p.lm0 / mg.p.lm0; // eq. 5.17
        let mut dstate = SMatrix::<f64, 6, 3>::zeros();
        dstate[(THETA, 0)] = 1.0;
        dstate[(fiber::<2>(0), 1)] = 1.0;
        dstate[(fiber::<2>(1), 1)] = rho;
        dstate[(crate::model::act::<2>(1), 2)] = 1.0;
        let problem = StaticProblem {
            start: Vector3::new(0.0, mg.p.lm0, 0.0),
            scale: Vector3::new(1.0, mg.p.lm0, 1.0),
            state: |x: &Vector3<f64>, step| {
                Vector6::new(x[0], 0.0, x[1], rho * x[1], ramp(a_mg, step), x[2])
            },
            dstate,
        };
        let x = self.solve_static(&problem, |step| {
            format!(
                "no equilibrium (eqs. 5.14-5.17) found at a_mg = {}",
                ramp(a_mg, step)
            )
        })?;
        if !(0.0..=1.0).contains(&x[2]) {
            return Err(ModelError::NoSolution(format!(
                "the equilibrium at a_mg = {a_mg} with equal relative lengths (eq. 5.17) needs \
                 a_sol = {:.4}, outside [0, 1]; use equilibrium_activations(a_mg, a_sol) instead",
                x[2]
            )));
        }
        let state = Vector6::new(x[0], 0.0, x[1], rho * x[1], a_mg, x[2]);
        Ok(self.at_rest(state, SVector::<f64, 2>::new(a_mg, x[2])))
    }

    /// eqs. 5.14-5.16 with both activations given (no eq. 5.17), as in Table 5.2's last rows;
    /// unknowns (θ, l_MG, l_SOL).
    pub fn equilibrium_activations(
        &self,
        a_mg: f64,
        a_sol: f64,
    ) -> Result<Equilibrium<2, 6>, ModelError> {
        check_activation("a_mg", a_mg)?;
        check_activation("a_sol", a_sol)?;
        let [mg, sol] = &self.units;
        let mut dstate = SMatrix::<f64, 6, 3>::zeros();
        dstate[(THETA, 0)] = 1.0;
        dstate[(fiber::<2>(0), 1)] = 1.0;
        dstate[(fiber::<2>(1), 2)] = 1.0;
        // The activations at step s are a · t with t = s / steps (not (a · s) / steps).
        let t = |step: usize| step as f64 / CONTINUATION_STEPS as f64;
        let problem = StaticProblem {
            start: Vector3::new(0.0, mg.p.lm0, sol.p.lm0),
            scale: Vector3::new(1.0, mg.p.lm0, sol.p.lm0),
            state: |x: &Vector3<f64>, step| {
                Vector6::new(x[0], 0.0, x[1], x[2], a_mg * t(step), a_sol * t(step))
            },
            dstate,
        };
        let x = self.solve_static(&problem, |step| {
            format!(
                "no equilibrium (eqs. 5.14-5.16) found at a_mg = {}, a_sol = {}",
                a_mg * t(step),
                a_sol * t(step)
            )
        })?;
        let state = Vector6::new(x[0], 0.0, x[1], x[2], a_mg, a_sol);
        Ok(self.at_rest(state, SVector::<f64, 2>::new(a_mg, a_sol)))
    }
}
