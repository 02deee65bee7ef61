//! Force-velocity relationship, eq. 4.12 (Thelen 2003, inverted for the implicit form).
//!
//! f_v(v, a) with the fibre velocity v = l̇_m in m/s and s(a) = (a_f + (1 − a_f) a) l̇_max:
//!
//! - shortening (v ≤ 0): f_v = (v + s) / (s − v/a_f)
//! - lengthening (v > 0): f_v = (2v(1 + 1/a_f) f̄_l + (f̄_l − 1)s) / (2v(1 + 1/a_f) + (f̄_l − 1)s)
//!
//! Both branches are monotone and bounded (f_v ∈ (−a_f, f̄_l)) and have no pole, so the implicit
//! fibre balance never divides by a·f_l.

use crate::lanes::{if_else, Real};

/// Value and partial derivatives of f_v.
#[derive(Debug, Clone, Copy)]
pub struct ForceVelocity<T = f64> {
    pub f: T,
    /// ∂f_v/∂v (s/m).
    pub df_dv: T,
    /// ∂f_v/∂a (eq. D.12 without evaluating at v = 0).
    pub df_da: T,
}

/// eq. 4.12 at fibre velocity `v` (m/s), activation `a`, maximum velocity `vmax_abs` (m/s).
#[inline(always)]
pub fn force_velocity<T: Real>(v: T, a: T, vmax_abs: T, af: T, flen: T) -> ForceVelocity<T> {
    let one = T::splat(1.0);
    let s = (af + (one - af) * a) * vmax_abs;
    let ds_da = (one - af) * vmax_abs;
    let (f, df_dv, df_ds) = if_else(
        v.le(T::splat(0.0)),
        || shortening(v, s, af),
        || lengthening(v, s, af, flen),
    );
    ForceVelocity {
        f,
        df_dv,
        df_da: df_ds * ds_da,
    }
}

/// f_v, ∂f_v/∂v and ∂f_v/∂s on the shortening branch (v ≤ 0), at s = s(a).
#[inline(always)]
fn shortening<T: Real>(v: T, s: T, af: T) -> (T, T, T) {
    let den = s - v / af;
    let f = (v + s) / den;
    // ∂/∂v: (den − (v+s)(−1/af)) / den²
    let df_dv = (den + (v + s) / af) / (den * den);
    // ∂/∂s: (den − (v+s)) / den² = −v(1 + 1/af)/den²
    let df_ds = (den - (v + s)) / (den * den);
    (f, df_dv, df_ds)
}

/// f_v, ∂f_v/∂v and ∂f_v/∂s on the lengthening branch (v > 0).
#[inline(always)]
fn lengthening<T: Real>(v: T, s: T, af: T, flen: T) -> (T, T, T) {
    let one = T::splat(1.0);
    let k = T::splat(2.0) * (one + one / af);
    let num = k * v * flen + (flen - one) * s;
    let den = k * v + (flen - one) * s;
    let f = num / den;
    let df_dv = (k * flen * den - num * k) / (den * den);
    let df_ds = ((flen - one) * den - num * (flen - one)) / (den * den);
    (f, df_dv, df_ds)
}
