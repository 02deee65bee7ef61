//! Passive fibre force, eq. 4.13, normalised by f_m0:
//! f_p(l̃) = (exp(k_pf (l̃ − 1)/ε_m) − 1) / (exp(k_pf) − 1) for l̃ > 1, and 0 when the fibre is
//! shorter than optimal (§4.5.1: "the passive force is zero" when the muscle shortens).

/// eq. 4.13 with k̄_1 = 1/(exp(k_pf) − 1) and k̄_2 = k_pf/ε_m (per l̃) derived once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassiveForce {
    k1: f64,
    k2: f64,
}

impl PassiveForce {
    pub fn new(kpf: f64, eps_m: f64) -> Self {
        PassiveForce {
            k1: 1.0 / (kpf.exp() - 1.0),
            k2: kpf / eps_m,
        }
    }

    /// f_p(l̃) and d f_p / d l̃ (eq. D.9).
    #[inline]
    pub fn force(&self, l: f64) -> (f64, f64) {
        if l <= 1.0 {
            return (0.0, 0.0);
        }
        let e = (self.k2 * (l - 1.0)).exp();
        (self.k1 * (e - 1.0), self.k1 * self.k2 * e)
    }
}
