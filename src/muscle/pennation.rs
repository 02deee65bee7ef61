//! Pennation at constant fibre thickness, eq. 4.8: l_m0 sin α_0 = l_m sin α.
//!
//! The projection of the fibre on the tendon is l_m cos α = sqrt(l_m² − (l_m0 sin α_0)²) (eq. 4.10).
//! Below the fibre length l_m0 sin α_0 / sin α_max the angle is held at α_max, so that cos α never
//! reaches 0 and the projection stays differentiable almost everywhere.

/// cos α, d(cos α)/d l_m (eq. D.10), and d(l_m cos α)/d l_m.
#[derive(Debug, Clone, Copy)]
pub struct PennationAt {
    pub cos: f64,
    pub dcos_dl: f64,
    pub dproj_dl: f64,
}

/// eq. 4.8 with the fibre thickness h = l_m0 sin α_0 and the clamp derived once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pennation {
    h: f64,
    sin_max: f64,
    cos_max: f64,
}

impl Pennation {
    pub fn new(lm0: f64, alpha0: f64, max_pennation: f64) -> Self {
        Pennation {
            h: lm0 * alpha0.sin(),
            sin_max: max_pennation.sin(),
            cos_max: max_pennation.cos(),
        }
    }

    #[inline]
    pub fn at(&self, lm: f64) -> PennationAt {
        let h = self.h;
        if lm * self.sin_max <= h {
            return PennationAt {
                cos: self.cos_max,
                dcos_dl: 0.0,
                dproj_dl: self.cos_max,
            };
        }
        let proj = (lm * lm - h * h).sqrt();
        PennationAt {
            cos: proj / lm,
            dcos_dl: h * h / (lm * lm * proj),
            dproj_dl: lm / proj,
        }
    }
}
