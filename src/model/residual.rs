//! The postural model as an implicit ODE F(ẏ, y, u) = 0 (eqs. 5.2-5.5 and 5.8-5.13).
//!
//! State y = [θ, θ̇, l_m,1..l_m,M, a_1..a_M] with θ in rad (positive forward), θ̇ in rad/s, fibre
//! lengths in m and activations in [0, 1]. With M = 1 this is the single-muscle system of
//! eqs. 4.4-4.6, with M = 2 the MG+SOL system of eqs. 4.17-4.21. The rows of F are
//!
//! - F_0 = ẏ_θ − θ̇                                            (eq. 5.2 / 5.8)
//! - F_1 = I_a θ̈ − ḡ sin θ + Σ_i f_m0,i f_t,i r_i − T_d         (eq. 5.3 / 5.9, N m)
//! - F_2+i = f_t,i − (a_i f_l f_v + f_p + β l̇_m,i/l̇_max) cos α_i  (eq. 5.4 / 5.10-5.11, normalised)
//! - F_2+M+i = ȧ_i − (u_i − a_i)/τ_i(a_i, u_i)                 (eq. 5.5 / 5.12-5.13, 1/s)
//!
//! T_d is the disturbance torque of §7.2.4 (positive forward, adding to the toppling torque).

use nalgebra::{SMatrix, SVector};

use crate::error::ModelError;
use crate::lanes::Real;
use crate::model::Body;
use crate::model::{act, fiber, OMEGA, THETA};
use crate::muscle::{activation_rate, activation_rate_on, Branch, Curve, UnitCore};
use crate::muscle::{MuscleTendonUnit, UnitEval};

/// The model with M muscles and N = 2 + 2M states.
#[derive(Debug, Clone, PartialEq)]
pub struct Model<const M: usize, const N: usize> {
    pub body: Body,
    pub units: [MuscleTendonUnit; M],
}

/// Residual and, on request, its Jacobians with respect to ẏ (F_K), y (F_y) and u (F_u), over
/// the scalar type `T` (f64, or lanes of four models).
pub struct Residual<const M: usize, const N: usize, T = f64> {
    pub f: SVector<T, N>,
    pub f_k: SMatrix<T, N, N>,
    pub f_y: SMatrix<T, N, N>,
    pub f_u: SMatrix<T, N, M>,
}

/// What the residual is evaluated from: the body's I_a and ḡ and the units, over the scalar type
/// `T`. [`Model`] is the f64 instance; `model::ModelLanes` holds four models as lanes. The
/// residual and its Jacobians ([`residual`], [`residual_jacobian_at`]) are written once over it.
pub trait ModelParts<const M: usize> {
    type T: Real;
    type F: Curve<Self::T>;
    /// I_a (kg m²).
    fn inertia(&self) -> Self::T;
    /// ḡ (N m).
    fn gbar(&self) -> Self::T;
    fn unit(&self, i: usize) -> &UnitCore<Self::T, Self::F>;
}

impl<const M: usize, const N: usize> ModelParts<M> for Model<M, N> {
    type T = f64;
    type F = crate::muscle::ForceLength;
    #[inline(always)]
    fn inertia(&self) -> f64 {
        self.body.inertia
    }
    #[inline(always)]
    fn gbar(&self) -> f64 {
        self.body.gbar
    }
    #[inline(always)]
    fn unit(&self, i: usize) -> &UnitCore {
        self.units[i].core()
    }
}

/// Every unit of `m` evaluated at (y, ẏ = k). Always inlined, as `UnitCore::eval` is, so that
/// the residual alone computes no partial derivative.
#[inline(always)]
pub fn units_at<P: ModelParts<M>, const M: usize, const N: usize>(
    m: &P,
    k: &SVector<P::T, N>,
    y: &SVector<P::T, N>,
) -> [UnitEval<P::T>; M] {
    // A loop rather than `std::array::from_fn`, which the optimiser keeps as a call.
    let mut ev = [UnitEval::default(); M];
    for (i, e) in ev.iter_mut().enumerate() {
        *e = m
            .unit(i)
            .eval(y[THETA], y[fiber::<M>(i)], k[fiber::<M>(i)], y[act::<M>(i)]);
    }
    ev
}

/// F(ẏ, y, u) only (the Newton iterations' right-hand side), with T_d = `td` (N m).
#[inline(always)]
pub fn residual<P: ModelParts<M>, const M: usize, const N: usize>(
    m: &P,
    k: &SVector<P::T, N>,
    y: &SVector<P::T, N>,
    u: &SVector<P::T, M>,
    td: P::T,
) -> SVector<P::T, N> {
    let ev = units_at(m, k, y);
    let mut f = SVector::<P::T, N>::from_element(P::T::splat(0.0));
    f[THETA] = k[THETA] - y[OMEGA];
    let mut torque = P::T::splat(0.0);
    for i in 0..M {
        torque += ev[i].torque;
        f[fiber::<M>(i)] = ev[i].residual;
        let (p, a) = (m.unit(i), y[act::<M>(i)]);
        let ar = activation_rate_on(u[i], a, p.tau_a, p.tau_d, u[i].gt(a));
        f[act::<M>(i)] = k[act::<M>(i)] - ar.rate;
    }
    f[OMEGA] = m.inertia() * k[OMEGA] - m.gbar() * y[THETA].sin() + torque - td;
    f
}

/// F and its Jacobians, all analytic, from the units evaluated at (k, y) ([`units_at`]).
/// `branch` picks the side of eq. 4.15 at u = a: where u ≠ a eq. 4.15 picks it (u > a
/// activates), and at u = a `Activation` activates and `Auto` and `Deactivation` do not.
#[inline(always)]
pub fn residual_jacobian_at<P: ModelParts<M>, const M: usize, const N: usize>(
    m: &P,
    ev: &[UnitEval<P::T>; M],
    k: &SVector<P::T, N>,
    y: &SVector<P::T, N>,
    u: &SVector<P::T, M>,
    td: P::T,
    branch: Branch,
) -> Residual<M, N, P::T> {
    let (zero, one) = (P::T::splat(0.0), P::T::splat(1.0));
    let mut f = SVector::<P::T, N>::from_element(zero);
    let mut f_k = SMatrix::<P::T, N, N>::from_element(zero);
    let mut f_y = SMatrix::<P::T, N, N>::from_element(zero);
    let mut f_u = SMatrix::<P::T, N, M>::from_element(zero);
    let (s, c) = y[THETA].sin_cos();

    f[THETA] = k[THETA] - y[OMEGA];
    f_k[(THETA, THETA)] = one;
    f_y[(THETA, OMEGA)] = -one;

    let mut torque = zero;
    let mut dtorque = zero;
    for i in 0..M {
        let (li, ai) = (fiber::<M>(i), act::<M>(i));
        let e = &ev[i];
        torque += e.torque;
        dtorque += e.dtorque_dtheta;
        f_y[(OMEGA, li)] = e.dtorque_dl;

        f[li] = e.residual;
        f_k[(li, li)] = e.dr_dv;
        f_y[(li, THETA)] = e.dr_dtheta;
        f_y[(li, li)] = e.dr_dl;
        f_y[(li, ai)] = e.dr_da;

        let p = m.unit(i);
        let (ui, a) = (u[i], y[ai]);
        let activating = match branch {
            Branch::Activation => ui.ge(a),
            Branch::Auto | Branch::Deactivation => ui.gt(a),
        };
        let ar = activation_rate_on(ui, a, p.tau_a, p.tau_d, activating);
        f[ai] = k[ai] - ar.rate;
        f_k[(ai, ai)] = one;
        f_y[(ai, ai)] = -ar.d_da;
        f_u[(ai, i)] = -ar.d_du;
    }
    f[OMEGA] = m.inertia() * k[OMEGA] - m.gbar() * s + torque - td;
    f_k[(OMEGA, OMEGA)] = m.inertia();
    f_y[(OMEGA, THETA)] = -m.gbar() * c + dtorque;
    Residual { f, f_k, f_y, f_u }
}

impl<const M: usize, const N: usize> Model<M, N> {
    /// The model of `body` and `units`; N = 2 + 2M is checked at compile time.
    pub fn new(body: Body, units: [MuscleTendonUnit; M]) -> Self {
        const { assert!(N == 2 + 2 * M, "a model with M muscles has 2 + 2M states") };
        Model { body, units }
    }

    /// Evaluate every unit at (y, ẏ) ([`units_at`]).
    #[inline(always)]
    pub fn units_at(&self, k: &SVector<f64, N>, y: &SVector<f64, N>) -> [UnitEval; M] {
        units_at(self, k, y)
    }

    /// F(ẏ, y, u) only (the Newton iterations' right-hand side; [`residual`]).
    #[inline]
    pub fn residual(
        &self,
        k: &SVector<f64, N>,
        y: &SVector<f64, N>,
        u: &SVector<f64, M>,
        td: f64,
    ) -> SVector<f64, N> {
        residual(self, k, y, u, td)
    }

    /// F and its Jacobians, all analytic. `branch` picks the side of eq. 4.15 at u = a.
    #[inline]
    pub fn residual_jacobian(
        &self,
        k: &SVector<f64, N>,
        y: &SVector<f64, N>,
        u: &SVector<f64, M>,
        td: f64,
        branch: Branch,
    ) -> Residual<M, N> {
        self.residual_jacobian_at(&self.units_at(k, y), k, y, u, td, branch)
    }

    /// [`Model::residual_jacobian`] from the units evaluated at (k, y) (`units_at`).
    #[inline]
    pub fn residual_jacobian_at(
        &self,
        ev: &[UnitEval; M],
        k: &SVector<f64, N>,
        y: &SVector<f64, N>,
        u: &SVector<f64, M>,
        td: f64,
        branch: Branch,
    ) -> Residual<M, N> {
        residual_jacobian_at(self, ev, k, y, u, td, branch)
    }

    /// Make the rows of F that are linear in ẏ hold exactly: given F = `f` at (`k`, y), move k's
    /// θ, θ̇ and activation entries so that rows 0, 1 and 2+M.. vanish (eqs. 5.2/5.8, 5.3/5.9,
    /// 5.5/5.12-5.13, whose ẏ coefficients are 1, I_a and 1), and zero those rows of `f`. The fibre
    /// rows do not depend on these entries, and no row's Jacobian depends on them, so the
    /// Jacobians at (k, y) are the Jacobians at the new k. This is how a new excitation or
    /// disturbance torque reaches the rates at the start of a step.
    #[inline]
    pub fn consistent_rates(&self, k: &mut SVector<f64, N>, f: &mut SVector<f64, N>) {
        k[THETA] -= f[THETA];
        f[THETA] = 0.0;
        k[OMEGA] -= f[OMEGA] / self.body.inertia;
        f[OMEGA] = 0.0;
        for i in 0..M {
            let ai = act::<M>(i);
            k[ai] -= f[ai];
            f[ai] = 0.0;
        }
    }

    /// ẏ of the implicit model at (y, u): θ̈ from eq. 4.4/4.17, l̇_m from the fibre balance,
    /// ȧ from eq. 4.16.
    pub fn derivatives(
        &self,
        y: &SVector<f64, N>,
        u: &SVector<f64, M>,
        td: f64,
    ) -> Result<SVector<f64, N>, ModelError> {
        let b = &self.body;
        let mut k = SVector::<f64, N>::zeros();
        k[THETA] = y[OMEGA];
        let mut torque = 0.0;
        for i in 0..M {
            let (li, ai) = (fiber::<M>(i), act::<M>(i));
            let unit = &self.units[i];
            let v = unit.fiber_velocity(y[THETA], y[li], y[ai]).ok_or_else(|| {
                ModelError::NoSolution(format!(
                    "the fibre balance (eq. 4.1) of muscle {i} does not determine l̇_m at \
                     l_m = {} m, a = {}: with a·f_l = 0 it needs fiber_damping > 0",
                    y[li], y[ai]
                ))
            })?;
            k[li] = v;
            torque += unit.eval(y[THETA], y[li], v, y[ai]).torque;
            let ar = activation_rate(u[i], y[ai], unit.p.tau_a, unit.p.tau_d, Branch::Auto);
            k[ai] = ar.rate;
        }
        k[OMEGA] = (b.gbar * y[THETA].sin() - torque + td) / b.inertia;
        Ok(k)
    }

    /// Ankle torque Σ f_m0 f_t r of all units at (θ, l_m) (N m).
    pub fn ankle_torque(&self, y: &SVector<f64, N>) -> f64 {
        (0..M)
            .map(|i| {
                let u = &self.units[i];
                u.p.fm0
                    * u.tendon_force_at(y[THETA], y[fiber::<M>(i)])
                    * u.geometry.lever(y[THETA]).moment_arm
            })
            .sum()
    }
}
