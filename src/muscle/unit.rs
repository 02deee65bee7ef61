//! One muscle-tendon unit: the implicit fibre balance of eq. 4.1 and the unit's ankle torque.
//!
//! In normalised form (forces divided by f_m0, as in Thelen 2003) the balance row of eqs. 5.4 and
//! 5.10-5.11 reads
//!
//! R = f_t(ε) − (a f_l(l̃) f_v(l̇_m, a) + f_p(l̃) + β l̇_m / l̇_max) cos α = 0,
//!
//! with l̃ = l_m/l_m0, ε = (l_mt(θ) − l_m cos α)/l_t0 − 1 (eq. 4.10) and β the fibre damping of
//! Millard et al. (2013), which vanishes at equilibrium. It is never divided by a·f_l or cos α.

use crate::lanes::{F64x4, Real, LANES};
use crate::muscle::force_velocity;
use crate::muscle::ForceLength;
use crate::muscle::MuscleGeometry;
use crate::muscle::PassiveForce;
use crate::muscle::Pennation;
use crate::muscle::Tendon;
use crate::muscle::{AsymmetricGaussian, Curve};
use crate::params::MuscleParams;

/// |R(0)| (normalised force) below which the fibre is taken to be at rest.
pub const ZERO_VELOCITY_RESIDUAL: f64 = 1e-12;

/// A muscle-tendon unit with its geometry and constants derived once at construction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleTendonUnit {
    pub p: MuscleParams,
    pub geometry: MuscleGeometry,
    pub force_length: ForceLength,
    /// l̇_max in m/s.
    pub vmax_abs: f64,
    pub fiber_damping: f64,
    pub max_pennation: f64,
    core: UnitCore,
}

/// What the unit's balance and torque are evaluated from, over the scalar type `T` (f64, or
/// [`F64x4`] for four units as lanes) and the force-length curve `F`: the physics of
/// [`UnitCore::eval`] is written once for both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitCore<T = f64, F = ForceLength> {
    pub geometry: MuscleGeometry<T>,
    pub force_length: F,
    pub tendon: Tendon<T>,
    pub passive: PassiveForce<T>,
    pub pennation: Pennation<T>,
    /// l_t0, l_m0 (m), f_m0 (N), a_f, f̄_l, l̇_max (m/s), β, τ_a, τ_d (s).
    pub lt0: T,
    pub lm0: T,
    pub fm0: T,
    pub af: T,
    pub flen: T,
    pub vmax_abs: T,
    pub fiber_damping: T,
    pub tau_a: T,
    pub tau_d: T,
}

/// Everything a unit contributes at one (θ, l_m, l̇_m, a): the balance residual R, the ankle torque
/// and their partial derivatives, plus the quantities reported in time series.
#[derive(Debug, Clone, Copy, Default)]
pub struct UnitEval<T = f64> {
    /// Balance residual R (normalised force).
    pub residual: T,
    pub dr_dtheta: T,
    pub dr_dl: T,
    pub dr_dv: T,
    pub dr_da: T,
    /// Ankle torque f_m0 f_t r (N m) and its partials.
    pub torque: T,
    pub dtorque_dtheta: T,
    pub dtorque_dl: T,
    /// Tendon force (N), moment arm (m), tendon length (m), muscle-tendon length (m).
    pub tendon_force: T,
    pub moment_arm: T,
    pub tendon_length: T,
    pub mt_length: T,
}

impl UnitCore {
    /// Four units as lanes; `None` unless all four use the asymmetric Gaussian (the curve the
    /// lanes evaluate).
    pub fn lanes(u: [&Self; LANES]) -> Option<UnitCore<F64x4, AsymmetricGaussian<F64x4>>> {
        let g = |f: fn(&UnitCore) -> f64| F64x4(u.map(f));
        Some(UnitCore {
            geometry: MuscleGeometry::lanes(u.map(|u| &u.geometry)),
            force_length: AsymmetricGaussian::lanes(u.map(|u| &u.force_length))?,
            tendon: Tendon::lanes(u.map(|u| &u.tendon)),
            passive: PassiveForce::lanes(u.map(|u| &u.passive)),
            pennation: Pennation::lanes(u.map(|u| &u.pennation)),
            lt0: g(|u| u.lt0),
            lm0: g(|u| u.lm0),
            fm0: g(|u| u.fm0),
            af: g(|u| u.af),
            flen: g(|u| u.flen),
            vmax_abs: g(|u| u.vmax_abs),
            fiber_damping: g(|u| u.fiber_damping),
            tau_a: g(|u| u.tau_a),
            tau_d: g(|u| u.tau_d),
        })
    }
}

impl<T: Real, F: Curve<T>> UnitCore<T, F> {
    /// Full evaluation at ankle angle θ, fibre length l_m, fibre velocity v = l̇_m and activation a.
    ///
    /// Always inlined: the residual alone (`Model::residual`, Newton's right-hand side) reads
    /// only `residual` and `torque`, and inlined the optimiser drops the partial derivatives it
    /// does not read (they are pure arithmetic), where a call would compute them all.
    #[inline(always)]
    pub fn eval(&self, theta: T, lm: T, v: T, a: T) -> UnitEval<T> {
        let one = T::splat(1.0);
        let lever = self.geometry.lever(theta);
        let pen = self.pennation.at(lm);
        let lt = lever.length - lm * pen.cos;
        let eps = lt / self.lt0 - one;
        let (ft, dft) = self.tendon.force(eps);
        let deps_dtheta = lever.moment_arm / self.lt0;
        let deps_dl = -pen.dproj_dl / self.lt0;

        let ln = lm / self.lm0;
        let (fl, dfl) = self.force_length.eval(ln);
        let (fp, dfp) = self.passive.force(ln);
        let fv = force_velocity(v, a, self.vmax_abs, self.af, self.flen);
        let beta = self.fiber_damping / self.vmax_abs;
        let fiber = a * fl * fv.f + fp + beta * v;
        let dfiber_dl = (a * fv.f * dfl + dfp) / self.lm0;

        let fm0 = self.fm0;
        let torque = fm0 * ft * lever.moment_arm;
        UnitEval {
            residual: ft - fiber * pen.cos,
            dr_dtheta: dft * deps_dtheta,
            dr_dl: dft * deps_dl - dfiber_dl * pen.cos - fiber * pen.dcos_dl,
            dr_dv: -(a * fl * fv.df_dv + beta) * pen.cos,
            dr_da: -fl * (fv.f + a * fv.df_da) * pen.cos,
            torque,
            dtorque_dtheta: fm0 * (dft * deps_dtheta * lever.moment_arm + ft * lever.dmoment_arm),
            dtorque_dl: fm0 * dft * deps_dl * lever.moment_arm,
            tendon_force: fm0 * ft,
            moment_arm: lever.moment_arm,
            tendon_length: lt,
            mt_length: lever.length,
        }
    }
}

impl MuscleTendonUnit {
    pub fn new(
        p: MuscleParams,
        geometry: MuscleGeometry,
        force_length: ForceLength,
        fiber_damping: f64,
        max_pennation: f64,
    ) -> Self {
        let vmax_abs = p.vmax * p.lm0;
        MuscleTendonUnit {
            p,
            geometry,
            force_length,
            vmax_abs,
            fiber_damping,
            max_pennation,
            core: UnitCore {
                geometry,
                force_length,
                tendon: Tendon::new(p.eps0, p.toe_ratio, p.ft_toe, p.kt, p.k_lin),
                passive: PassiveForce::new(p.kpf, p.eps_m),
                pennation: Pennation::new(p.lm0, p.alpha0, max_pennation),
                lt0: p.lt0,
                lm0: p.lm0,
                fm0: p.fm0,
                af: p.af,
                flen: p.flen,
                vmax_abs,
                fiber_damping,
                tau_a: p.tau_a,
                tau_d: p.tau_d,
            },
        }
    }

    /// What [`UnitCore::eval`] evaluates.
    #[inline(always)]
    pub fn core(&self) -> &UnitCore {
        &self.core
    }

    /// Full evaluation at ankle angle θ, fibre length l_m, fibre velocity v = l̇_m and activation
    /// a ([`UnitCore::eval`]).
    #[inline(always)]
    pub fn eval(&self, theta: f64, lm: f64, v: f64, a: f64) -> UnitEval {
        self.core.eval(theta, lm, v, a)
    }

    /// Tendon force (normalised) at (θ, l_m), without the fibre side.
    #[inline]
    pub fn tendon_force_at(&self, theta: f64, lm: f64) -> f64 {
        let c = &self.core;
        let lever = c.geometry.lever(theta);
        let lt = lever.length - lm * c.pennation.at(lm).cos;
        c.tendon.force(lt / self.p.lt0 - 1.0).0
    }

    /// Solve the balance R(v) = 0 for the fibre velocity v at fixed (θ, l_m, a).
    ///
    /// R is non-increasing in v, strictly decreasing when a·f_l > 0 or β > 0. Returns `None` where
    /// the balance does not determine v (a·f_l = 0 and β = 0) or has no finite root.
    pub fn fiber_velocity(&self, theta: f64, lm: f64, a: f64) -> Option<f64> {
        let r = |v: f64| self.eval(theta, lm, v, a);
        let r0 = r(0.0);
        if r0.residual.abs() <= ZERO_VELOCITY_RESIDUAL {
            // Balanced at rest (an equilibrium): l̇_m = 0 exactly, on eq. 4.12's shortening
            // branch, so that the force-velocity kink at 0 is not chosen by round-off.
            return Some(0.0);
        }
        // Bracket: R decreases with v, so R(0) > 0 means the root lies at v > 0.
        let dir = if r0.residual > 0.0 { 1.0 } else { -1.0 };
        let (mut lo, mut hi) = (0.0, 0.0);
        let mut step = self.vmax_abs;
        let mut found = false;
        for _ in 0..80 {
            let v = dir * step;
            if r(v).residual * dir <= 0.0 {
                if dir > 0.0 {
                    hi = v;
                } else {
                    lo = v;
                }
                found = true;
                break;
            }
            if dir > 0.0 {
                lo = v;
            } else {
                hi = v;
            }
            step *= 2.0;
        }
        if !found {
            return None;
        }
        // Safeguarded Newton inside [lo, hi], where R(lo) > 0 > R(hi).
        let mut v = 0.5 * (lo + hi);
        for _ in 0..200 {
            let e = r(v);
            if e.residual.abs() < 1e-14 {
                return Some(v);
            }
            if e.residual > 0.0 {
                lo = v;
            } else {
                hi = v;
            }
            if (hi - lo).abs() <= 1e-15 * (1.0 + v.abs()) {
                break;
            }
            let newton = if e.dr_dv != 0.0 {
                v - e.residual / e.dr_dv
            } else {
                f64::NAN
            };
            v = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
        }
        Some(v)
    }
}
