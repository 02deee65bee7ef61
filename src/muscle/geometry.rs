//! Musculoskeletal geometry of the ankle (§4.3.1, Fig. 4.2).
//!
//! - eq. 4.9: l_mt,i(θ) = sqrt(d_0² + d_i² − 2 d_0 d_i cos(φ − φ_i + θ)), with φ_i = atan(b / l_i)
//! - eq. 4.11: r_i(θ) = d_0 d_i sin(φ − φ_i + θ) / l_mt,i, which is exactly d l_mt,i / dθ
//! - eq. D.2: dr_i/dθ = (d_0 d_i cos(φ − φ_i + θ) − r_i²) / l_mt,i
//!
//! §4.3.1.5 tunes the foot angle φ so that at θ = 0 the MG has l_m = l_m0 and l_t = l_t0, and then the
//! SOL's tendon slack length so that the SOL satisfies the same rest condition with that φ.

use crate::error::ModelError;
use crate::lanes::{F64x4, Real, LANES};

/// Fixed geometry of one muscle's line of action about the ankle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleGeometry<T = f64> {
    /// d_0: insertion-to-joint distance (m).
    pub d0: T,
    /// d_i: origin-to-joint distance (m).
    pub di: T,
    /// φ − φ_i: angle of the triangle T-A-O_i at θ = 0 (rad).
    pub psi0: T,
}

/// l_mt(θ), r(θ) = dl_mt/dθ and dr/dθ.
#[derive(Debug, Clone, Copy)]
pub struct Lever<T = f64> {
    pub length: T,
    pub moment_arm: T,
    pub dmoment_arm: T,
}

impl MuscleGeometry {
    /// Geometry from d_0, the origin distance l_i (= d_i, Table B.2), offset b and foot angle φ.
    pub fn new(d0: f64, origin_distance: f64, origin_offset: f64, foot_angle: f64) -> Self {
        let phi_i = (origin_offset / origin_distance).atan();
        MuscleGeometry {
            d0,
            di: origin_distance,
            psi0: foot_angle - phi_i,
        }
    }

    /// The geometries of four units as lanes.
    pub fn lanes(g: [&Self; LANES]) -> MuscleGeometry<F64x4> {
        MuscleGeometry {
            d0: F64x4(g.map(|g| g.d0)),
            di: F64x4(g.map(|g| g.di)),
            psi0: F64x4(g.map(|g| g.psi0)),
        }
    }
}

impl<T: Real> MuscleGeometry<T> {
    /// eqs. 4.9, 4.11 and D.2 at ankle angle θ (rad, positive forward).
    #[inline(always)]
    pub fn lever(&self, theta: T) -> Lever<T> {
        let (s, c) = (self.psi0 + theta).sin_cos();
        let dd = self.d0 * self.di;
        let length = (self.d0 * self.d0 + self.di * self.di - T::splat(2.0) * dd * c).sqrt();
        let moment_arm = dd * s / length;
        Lever {
            length,
            moment_arm,
            dmoment_arm: (dd * c - moment_arm * moment_arm) / length,
        }
    }
}

/// §4.3.1.5: the foot angle φ at which a muscle-tendon unit of rest length `rest_length`
/// (= l_t0 + l_m0 cos α_0) spans insertion and origin at θ = 0.
pub fn tune_foot_angle(
    d0: f64,
    origin_distance: f64,
    origin_offset: f64,
    rest_length: f64,
) -> Result<f64, ModelError> {
    let di = origin_distance;
    let cos_psi = (d0 * d0 + di * di - rest_length * rest_length) / (2.0 * d0 * di);
    if !(-1.0..=1.0).contains(&cos_psi) {
        return Err(ModelError::NoSolution(format!(
            "foot-angle tuning (§4.3.1.5) has no solution: a muscle-tendon rest length of {rest_length:.4} m \
             cannot span d_0 = {d0} m and d_i = {di} m (it must lie in [{:.4}, {:.4}] m)",
            (di - d0).abs(),
            di + d0
        )));
    }
    Ok(cos_psi.acos() + (origin_offset / di).atan())
}
