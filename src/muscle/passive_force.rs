//! Passive fibre force, eq. 4.13, normalised by f_m0:
//! f_p(l̃) = (exp(k_pf (l̃ − 1)/ε_m) − 1) / (exp(k_pf) − 1) for l̃ > 1, and 0 when the fibre is
//! shorter than optimal (§4.5.1: "the passive force is zero" when the muscle shortens).

use crate::lanes::{if_else, F64x4, Real, LANES};

/// eq. 4.13 with k̄_1 = 1/(exp(k_pf) − 1) and k̄_2 = k_pf/ε_m (per l̃) derived once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassiveForce<T = f64> {
    k1: T,
    k2: T,
}

impl PassiveForce {
    pub fn new(kpf: f64, eps_m: f64) -> Self {
        PassiveForce {
            k1: 1.0 / (kpf.exp() - 1.0),
            k2: kpf / eps_m,
        }
    }

    /// Four units' passive force as lanes.
    pub fn lanes(p: [&Self; LANES]) -> PassiveForce<F64x4> {
        PassiveForce {
            k1: F64x4(p.map(|p| p.k1)),
            k2: F64x4(p.map(|p| p.k2)),
        }
    }
}

impl<T: Real> PassiveForce<T> {
    /// f_p(l̃) and d f_p / d l̃ (eq. D.9).
    #[inline(always)]
    pub fn force(&self, l: T) -> (T, T) {
        let zero = T::splat(0.0);
        if_else(l.le(T::splat(1.0)), || (zero, zero), || self.stretched(l))
    }

    /// f_p and its slope for l̃ > 1.
    #[inline(always)]
    fn stretched(&self, l: T) -> (T, T) {
        let one = T::splat(1.0);
        let e = (self.k2 * (l - one)).exp();
        (self.k1 * (e - one), self.k1 * self.k2 * e)
    }
}
