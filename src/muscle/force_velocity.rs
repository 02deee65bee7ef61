//! Force-velocity relationship, eq. 4.12 (Thelen 2003, inverted for the implicit form).
//!
//! f_v(v, a) with the fibre velocity v = l̇_m in m/s and s(a) = (a_f + (1 − a_f) a) l̇_max:
//!
//! - shortening (v ≤ 0): f_v = (v + s) / (s − v/a_f)
//! - lengthening (v > 0): f_v = (2v(1 + 1/a_f) f̄_l + (f̄_l − 1)s) / (2v(1 + 1/a_f) + (f̄_l − 1)s)
//!
//! Both branches are monotone and bounded (f_v ∈ (−a_f, f̄_l)) and have no pole, so the implicit
//! fibre balance never divides by a·f_l.

/// Value and partial derivatives of f_v.
#[derive(Debug, Clone, Copy)]
pub struct ForceVelocity {
    pub f: f64,
    /// ∂f_v/∂v (s/m).
    pub df_dv: f64,
    /// ∂f_v/∂a (eq. D.12 without evaluating at v = 0).
    pub df_da: f64,
}

/// eq. 4.12 at fibre velocity `v` (m/s), activation `a`, maximum velocity `vmax_abs` (m/s).
#[inline]
pub fn force_velocity(v: f64, a: f64, vmax_abs: f64, af: f64, flen: f64) -> ForceVelocity {
    let s = (af + (1.0 - af) * a) * vmax_abs;
    let ds_da = (1.0 - af) * vmax_abs;
    if v <= 0.0 {
        let den = s - v / af;
        let f = (v + s) / den;
        // ∂/∂v: (den − (v+s)(−1/af)) / den²
        let df_dv = (den + (v + s) / af) / (den * den);
        // ∂/∂s: (den − (v+s)) / den² = −v(1 + 1/af)/den²
        let df_ds = (den - (v + s)) / (den * den);
        ForceVelocity {
            f,
            df_dv,
            df_da: df_ds * ds_da,
        }
    } else {
        let k = 2.0 * (1.0 + 1.0 / af);
        let num = k * v * flen + (flen - 1.0) * s;
        let den = k * v + (flen - 1.0) * s;
        let f = num / den;
        let df_dv = (k * flen * den - num * k) / (den * den);
        let df_ds = ((flen - 1.0) * den - num * (flen - 1.0)) / (den * den);
        ForceVelocity {
            f,
            df_dv,
            df_da: df_ds * ds_da,
        }
    }
}
