//! Tendon force-strain relationship, eq. 4.7 (Thelen 2003), normalised by f_m0.
//!
//! With strain ε = l_t/l_t0 − 1, toe end ε_t = 0.609 ε_0 and k_1 = 1.712/ε_0:
//! f_t = k_1(ε − ε_t) + f̄_t above ε_t; f_t = k_2(exp(k_t ε/ε_t) − 1) with k_2 = f̄_t/(exp(k_t) − 1)
//! on the toe; and 0 when slack (ε ≤ 0): a tendon never pushes.

/// eq. 4.7 with its constants derived once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tendon {
    eps_t: f64,
    ft_toe: f64,
    k1: f64,
    k2: f64,
    kt_over_eps_t: f64,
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

    /// Normalised tendon force and its derivative with respect to strain.
    #[inline]
    pub fn force(&self, eps: f64) -> (f64, f64) {
        if eps <= 0.0 {
            (0.0, 0.0)
        } else if eps > self.eps_t {
            (self.k1 * (eps - self.eps_t) + self.ft_toe, self.k1)
        } else {
            let e = (self.kt_over_eps_t * eps).exp();
            (self.k2 * (e - 1.0), self.k2 * self.kt_over_eps_t * e)
        }
    }
}
