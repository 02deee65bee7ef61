//! Pennation at constant fibre thickness, eq. 4.8: l_m0 sin α_0 = l_m sin α.
//!
//! The projection of the fibre on the tendon is l_m cos α = sqrt(l_m² − (l_m0 sin α_0)²) (eq. 4.10).
//! Below the fibre length l_m0 sin α_0 / sin α_max the angle is held at α_max, so that cos α never
//! reaches 0 and the projection stays differentiable almost everywhere.

use crate::lanes::{if_else, F64x4, Real, LANES};

/// cos α, d(cos α)/d l_m (eq. D.10), and d(l_m cos α)/d l_m.
#[derive(Debug, Clone, Copy)]
pub struct PennationAt<T = f64> {
    pub cos: T,
    pub dcos_dl: T,
    pub dproj_dl: T,
}

/// eq. 4.8 with the fibre thickness h = l_m0 sin α_0 and the clamp derived once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pennation<T = f64> {
    h: T,
    sin_max: T,
    cos_max: T,
}

impl Pennation {
    pub fn new(lm0: f64, alpha0: f64, max_pennation: f64) -> Self {
        Pennation {
            h: lm0 * alpha0.sin(),
            sin_max: max_pennation.sin(),
            cos_max: max_pennation.cos(),
        }
    }

    /// Four units' pennation as lanes.
    pub fn lanes(p: [&Self; LANES]) -> Pennation<F64x4> {
        Pennation {
            h: F64x4(p.map(|p| p.h)),
            sin_max: F64x4(p.map(|p| p.sin_max)),
            cos_max: F64x4(p.map(|p| p.cos_max)),
        }
    }
}

impl<T: Real> Pennation<T> {
    #[inline(always)]
    pub fn at(&self, lm: T) -> PennationAt<T> {
        let h = self.h;
        let (cos, dcos_dl, dproj_dl) = if_else(
            (lm * self.sin_max).le(h),
            || (self.cos_max, T::splat(0.0), self.cos_max),
            || free(h, lm),
        );
        PennationAt {
            cos,
            dcos_dl,
            dproj_dl,
        }
    }
}

/// cos α and its slopes where the angle is not clamped (l_m sin α_max > h).
#[inline(always)]
fn free<T: Real>(h: T, lm: T) -> (T, T, T) {
    let proj = (lm * lm - h * h).sqrt();
    (proj / lm, h * h / (lm * lm * proj), lm / proj)
}
