//! Tendon force-strain relationship, eq. 4.7 (Thelen 2003), normalised by f_m0.
//!
//! With strain ε = l_t/l_t0 − 1, toe end ε_t = 0.609 ε_0 and k_1 = 1.712/ε_0:
//! f_t = k_1(ε − ε_t) + f̄_t above ε_t; f_t = k_2(exp(k_t ε/ε_t) − 1) with k_2 = f̄_t/(exp(k_t) − 1)
//! on the toe; and 0 when slack (ε ≤ 0): a tendon never pushes.

use crate::lanes::{F64x4, Mask, Real, Select, LANES};

/// eq. 4.7 with its constants derived once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tendon<T = f64> {
    eps_t: T,
    ft_toe: T,
    k1: T,
    k2: T,
    kt_over_eps_t: T,
}

impl Tendon {
    pub fn new(eps0: f64, toe_ratio: f64, ft_toe: f64, kt: f64, k_lin: f64) -> Self {
        let eps_t = toe_ratio * eps0;
        Tendon {
            eps_t,
            ft_toe,
            k1: k_lin / eps0,
            k2: ft_toe / (kt.exp() - 1.0),
            kt_over_eps_t: kt / eps_t,
        }
    }

    /// Four units' tendons as lanes.
    pub fn lanes(t: [&Self; LANES]) -> Tendon<F64x4> {
        Tendon {
            eps_t: F64x4(t.map(|t| t.eps_t)),
            ft_toe: F64x4(t.map(|t| t.ft_toe)),
            k1: F64x4(t.map(|t| t.k1)),
            k2: F64x4(t.map(|t| t.k2)),
            kt_over_eps_t: F64x4(t.map(|t| t.kt_over_eps_t)),
        }
    }
}

impl<T: Real> Tendon<T> {
    /// Normalised tendon force and its derivative with respect to strain.
    #[inline(always)]
    pub fn force(&self, eps: T) -> (T, T) {
        let zero = T::splat(0.0);
        let (slack, linear) = (eps.le(zero), eps.gt(self.eps_t));
        // The toe's exp only where a lane is on the toe (a plain `if`, which the optimiser
        // inlines where it would not a closure this size).
        let toe = if slack.or(linear).all() {
            (zero, zero)
        } else {
            self.toe(eps)
        };
        let taut = Select::select(linear, self.linear(eps), toe);
        Select::select(slack, (zero, zero), taut)
    }

    /// Above the toe (ε > ε_t).
    #[inline(always)]
    fn linear(&self, eps: T) -> (T, T) {
        (self.k1 * (eps - self.eps_t) + self.ft_toe, self.k1)
    }

    /// On the toe (0 < ε ≤ ε_t).
    #[inline(always)]
    fn toe(&self, eps: T) -> (T, T) {
        let e = (self.kt_over_eps_t * eps).exp();
        (
            self.k2 * (e - T::splat(1.0)),
            self.k2 * self.kt_over_eps_t * e,
        )
    }
}
