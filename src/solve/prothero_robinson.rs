//! The Prothero–Robinson problem, the solvers' reference problem with a known solution
//! (Prothero & Robinson 1974; Hairer & Wanner II, §IV.15):
//!
//! y' = λ (y − g(t)) + g'(t), g(t) = sin t, y(0) = g(0) = 0, whose solution is y = g(t) for every
//! λ. With λ ≪ 0 and |λ h| ≫ 1 it is stiff, and a method's order can drop to its stage order
//! plus one (order reduction). It is written autonomously, with t as a state:
//! F(ẏ, y) = [ẏ_0 − 1, ẏ_1 − λ (y_1 − sin y_0) − cos y_0] = 0.

use nalgebra::{Matrix2, SVector, Vector2};

use super::system::{ImplicitSystem, Integrand, Jacobian};

/// The problem with stiffness λ (1/s, negative).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProtheroRobinson {
    pub lambda: f64,
}

impl ProtheroRobinson {
    /// The exact solution [t, sin t] at time t.
    pub fn exact(t: f64) -> Vector2<f64> {
        Vector2::new(t, t.sin())
    }

    /// ẏ at y: [1, λ (y_1 − sin t) + cos t].
    fn rates(&self, y: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(1.0, self.lambda * (y[1] - y[0].sin()) + y[0].cos())
    }
}

impl ImplicitSystem<2> for ProtheroRobinson {
    type Input = ();

    fn residual(&self, k: &Vector2<f64>, y: &Vector2<f64>, _: &()) -> Vector2<f64> {
        k - self.rates(y)
    }

    fn jacobian(&self, k: &Vector2<f64>, y: &Vector2<f64>, _: &()) -> Jacobian<2> {
        let (s, c) = y[0].sin_cos();
        Jacobian {
            f: k - self.rates(y),
            f_k: Matrix2::identity(),
            // ∂/∂t of −λ (y_1 − sin t) − cos t is λ cos t + sin t; ∂/∂y_1 is −λ.
            f_y: Matrix2::new(0.0, 0.0, self.lambda * c + s, -self.lambda),
        }
    }

    /// Every row is linear in ẏ with coefficient 1: k − F is consistent.
    fn consistent_rates(&self, k: &mut SVector<f64, 2>, f: &mut SVector<f64, 2>) {
        *k -= *f;
        *f = SVector::zeros();
    }

    fn scale(&self) -> Vector2<f64> {
        Vector2::repeat(1.0)
    }

    fn start(&self, y: Vector2<f64>, _consistent: bool) -> Integrand<2> {
        Integrand {
            y,
            k: self.rates(&y),
        }
    }
}
