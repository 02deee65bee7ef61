//! The model as an [`ImplicitSystem`] for the solvers: the residual and its Jacobians (input
//! (u, T_d), held over a step), the scale of each state component, consistent starting rates and
//! the projection onto the admissible set.

use nalgebra::SVector;

use crate::model::{act, fiber, Model, OMEGA, THETA};
use crate::muscle::Branch;
use crate::solve::{self, ImplicitSystem, Integrand, IntegratorOptions, Jacobian};

/// Shortest admissible fibre, as a fraction of l_m0 (below the asymmetric Gaussian's zero at 0.46).
pub const MIN_FIBER_RATIO: f64 = 0.4;

impl<const M: usize, const N: usize> ImplicitSystem<N> for Model<M, N> {
    /// The excitation u (clipped to [0, 1] by the caller) and the disturbance torque T_d (N m).
    type Input = (SVector<f64, M>, f64);

    #[inline]
    fn residual(
        &self,
        k: &SVector<f64, N>,
        y: &SVector<f64, N>,
        (u, td): &Self::Input,
    ) -> SVector<f64, N> {
        Model::residual(self, k, y, u, *td)
    }

    #[inline]
    fn jacobian(
        &self,
        k: &SVector<f64, N>,
        y: &SVector<f64, N>,
        (u, td): &Self::Input,
    ) -> Jacobian<N> {
        let r = self.residual_jacobian(k, y, u, *td, Branch::Auto);
        Jacobian {
            f: r.f,
            f_k: r.f_k,
            f_y: r.f_y,
        }
    }

    #[inline]
    fn consistent_rates(&self, k: &mut SVector<f64, N>, f: &mut SVector<f64, N>) {
        Model::consistent_rates(self, k, f)
    }

    /// θ in rad, θ̇ in 10 rad/s, l_m in l_m0, a as it is.
    fn scale(&self) -> SVector<f64, N> {
        let mut s = SVector::<f64, N>::repeat(1.0);
        s[OMEGA] = 10.0;
        for i in 0..M {
            s[fiber::<M>(i)] = self.units[i].p.lm0;
        }
        s
    }

    /// a ∈ [0, 1] and l_m ≥ [`MIN_FIBER_RATIO`] l_m0 (the fibre cannot shorten past its thick
    /// filaments; the asymmetric Gaussian is already zero there); a projected component's rate
    /// is zeroed.
    fn project(&self, z: &mut Integrand<N>) -> bool {
        let mut moved = false;
        for i in 0..M {
            let (li, ai) = (fiber::<M>(i), act::<M>(i));
            let floor = MIN_FIBER_RATIO * self.units[i].p.lm0;
            if z.y[li] < floor {
                z.y[li] = floor;
                z.k[li] = 0.0;
                moved = true;
            }
            let a = z.y[ai].clamp(0.0, 1.0);
            if a != z.y[ai] {
                z.y[ai] = a;
                z.k[ai] = 0.0;
                moved = true;
            }
        }
        moved
    }

    /// SDIRK's Newton starts from rest derivatives (θ̇ for θ, 0 elsewhere). The linearly implicit
    /// Rodas3 (`consistent`) needs consistent rates: the fibre velocities solve the fibre balance
    /// (`MuscleTendonUnit::fiber_velocity`) where it determines them, 0 where it does not
    /// (a·f_l = 0 with no damping); the rates of θ, θ̇ and a follow at the first step
    /// (`consistent_rates`).
    fn start(&self, y: SVector<f64, N>, consistent: bool) -> Integrand<N> {
        let mut k = SVector::zeros();
        k[THETA] = y[OMEGA];
        let mut z = Integrand { y, k };
        if !consistent {
            return z;
        }
        for i in 0..M {
            z.k[fiber::<M>(i)] = self.fiber_rate(&y, i);
        }
        z
    }
}

impl<const M: usize, const N: usize> Model<M, N> {
    /// Unit `i`'s consistent fibre velocity l̇_m (m/s) at state y: the root of its fibre balance
    /// (`MuscleTendonUnit::fiber_velocity`), 0 where the balance does not determine it. The
    /// starting rate of Rodas3 and the spindle's velocity signal (`env::sensing`).
    pub fn fiber_rate(&self, y: &SVector<f64, N>, i: usize) -> f64 {
        let v = self.units[i].fiber_velocity(y[THETA], y[fiber::<M>(i)], y[act::<M>(i)]);
        v.filter(|v| v.is_finite()).unwrap_or(0.0)
    }

    /// The integration state that starts `opts.method` at y (`ImplicitSystem::start`).
    pub fn integrand(&self, y: SVector<f64, N>, opts: &IntegratorOptions) -> Integrand<N> {
        solve::start(self, y, opts)
    }
}
