//! Pennation at constant fibre thickness, eq. 4.8: l_m0 sin α_0 = l_m sin α.
//!
//! The projection of the fibre on the tendon is l_m cos α = sqrt(l_m² − (l_m0 sin α_0)²) (eq. 4.10).
//! Below the fibre length l_m0 sin α_0 / sin α_max the angle is held at α_max, so that cos α never
//! reaches 0 and the projection stays differentiable almost everywhere.

/// cos α, d(cos α)/d l_m (eq. D.10), and d(l_m cos α)/d l_m.
#[derive(Debug, Clone, Copy)]
pub struct Pennation {
    pub cos: f64,
    pub dcos_dl: f64,
    pub dproj_dl: f64,
}

#[inline]
pub fn pennation(lm: f64, lm0: f64, alpha0: f64, max_pennation: f64) -> Pennation {
    let h = lm0 * alpha0.sin();
    let sin_max = max_pennation.sin();
    if lm * sin_max <= h {
        let cos = max_pennation.cos();
        return Pennation {
            cos,
            dcos_dl: 0.0,
            dproj_dl: cos,
        };
    }
    let proj = (lm * lm - h * h).sqrt();
    let cos = proj / lm;
    Pennation {
        cos,
        dcos_dl: h * h / (lm * lm * proj),
        dproj_dl: lm / proj,
    }
}
