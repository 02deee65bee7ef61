//! Passive fibre force, eq. 4.13, normalised by f_m0:
//! f_p(l̃) = (exp(k_pf (l̃ − 1)/ε_m) − 1) / (exp(k_pf) − 1) for l̃ > 1, and 0 when the fibre is
//! shorter than optimal (§4.5.1: "the passive force is zero" when the muscle shortens).

/// f_p(l̃) and d f_p / d l̃ (eq. D.9).
#[inline]
pub fn passive_force(l: f64, kpf: f64, eps_m: f64) -> (f64, f64) {
    if l <= 1.0 {
        return (0.0, 0.0);
    }
    let k2 = kpf / eps_m;
    let k1 = 1.0 / (kpf.exp() - 1.0);
    let e = (k2 * (l - 1.0)).exp();
    (k1 * (e - 1.0), k1 * k2 * e)
}
