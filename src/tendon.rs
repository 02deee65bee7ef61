//! Tendon force-strain relationship, eq. 4.7 (Thelen 2003), normalised by f_m0.
//!
//! With strain ε = l_t/l_t0 − 1, toe end ε_t = 0.609 ε_0 and k_1 = 1.712/ε_0:
//! f_t = k_1(ε − ε_t) + f̄_t above ε_t; f_t = k_2(exp(k_t ε/ε_t) − 1) with k_2 = f̄_t/(exp(k_t) − 1)
//! on the toe; and 0 when slack (ε ≤ 0): a tendon never pushes.

/// Normalised tendon force and its derivative with respect to strain.
#[inline]
pub fn tendon_force(
    eps: f64,
    eps0: f64,
    toe_ratio: f64,
    ft_toe: f64,
    kt: f64,
    k_lin: f64,
) -> (f64, f64) {
    if eps <= 0.0 {
        return (0.0, 0.0);
    }
    let eps_t = toe_ratio * eps0;
    if eps > eps_t {
        let k1 = k_lin / eps0;
        (k1 * (eps - eps_t) + ft_toe, k1)
    } else {
        let k2 = ft_toe / (kt.exp() - 1.0);
        let e = (kt * eps / eps_t).exp();
        (k2 * (e - 1.0), k2 * kt / eps_t * e)
    }
}
