//! Fixed-step implicit integration of F(ẏ, y, u) = 0 with stiffly accurate, L-stable SDIRK methods
//! (SDIRK3, the default) or a linearly implicit Rosenbrock method (Rodas3).
//!
//! **Rodas3** (Sandu et al. 1997; Hairer & Wanner II, §IV.7 and §VI.4) treats the stage derivative
//! K = ẏ as the algebraic variable of the index-1 DAE y' = K, 0 = F(K, y) and takes one Rosenbrock
//! step of it: one residual with its Jacobians, one LU of F_K + hγ F_y, four linear solves and
//! two more residuals. The rows of F that are linear in ẏ (θ, θ̇, a) are first made consistent
//! with the new excitation and disturbance (`Model::consistent_rates`), which is exact and free.
//! The embedded order-2 solution gives a local error estimate; a step whose estimate exceeds
//! `IntegratorOptions::local_tol` is split in halves, recursively, like a failed Newton step
//! (at the deepest split a finite step is accepted).
//!
//! **SDIRK.** Each stage solves F(K_i, y_n + h Σ_j a_ij K_j) = 0 for the stage derivative K_i by simplified
//! Newton: the iteration matrix F_K + hγ F_y is formed from the analytic Jacobians once per step
//! and refreshed only when the iteration contracts too slowly. Because the unknown is the stage
//! derivative, the same code integrates the implicit ODE (β > 0) and the index-1 DAE that it
//! becomes with fibre_damping = 0; nothing divides by a·f_l or cos α (eq. 4.3's singularity).
//!
//! If Newton fails, the step is split in halves, recursively. Nothing in a step allocates.
//! After each step the state is projected onto the admissible set: a ∈ [0, 1] and
//! l_m ≥ `MIN_FIBER_RATIO` l_m0 (the fibre cannot shorten past its thick filaments; the asymmetric
//! Gaussian is already zero there). Projections are counted in [`StepStats`].

use nalgebra::{Const, DimMin, SVector};

use crate::activation::Branch;
use crate::model::{act, fiber, Model, OMEGA, THETA};

/// Shortest admissible fibre, as a fraction of l_m0 (below the asymmetric Gaussian's zero at 0.46).
pub const MIN_FIBER_RATIO: f64 = 0.4;

/// A Butcher tableau of a stiffly accurate SDIRK method with at most three stages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tableau {
    pub stages: usize,
    pub a: [[f64; 3]; 3],
    pub gamma: f64,
    pub order: u32,
    pub name: &'static str,
}

/// A Rosenbrock method with at most four stages, in the transformed form of Hairer & Wanner
/// (VI.4, eq. 4.7'): (M/(hγ) − J) U_i = f(z_n + Σ_j a_ij U_j) + M Σ_j (c_ij/h) U_j,
/// z_{n+1} = z_n + Σ_i m_i U_i, with the error estimate Σ_i e_i U_i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RosenbrockTableau {
    pub stages: usize,
    pub gamma: f64,
    pub a: [[f64; 4]; 4],
    pub c: [[f64; 4]; 4],
    pub m: [f64; 4],
    pub e: [f64; 4],
    /// Whether stage i evaluates f afresh (otherwise it reuses stage i − 1's value: a_i = a_{i−1}).
    pub new_f: [bool; 4],
    pub order: u32,
}

/// Rodas3: 4 stages, order 3 (embedded order 2), L-stable, stiffly accurate (m = a_4 + e_4), for
/// index-1 DAEs. Coefficients of Sandu, Verwer, Blom et al. (1997), "Benchmarking stiff ODE
/// solvers for atmospheric chemistry problems II: Rosenbrock solvers", Atmos. Env. 31, 3459.
pub const RODAS3: RosenbrockTableau = RosenbrockTableau {
    stages: 4,
    gamma: 0.5,
    a: [
        [0.0; 4],
        [0.0, 0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0, 0.0],
        [2.0, 0.0, 1.0, 0.0],
    ],
    c: [
        [0.0; 4],
        [4.0, 0.0, 0.0, 0.0],
        [1.0, -1.0, 0.0, 0.0],
        [1.0, -1.0, -8.0 / 3.0, 0.0],
    ],
    m: [2.0, 0.0, 1.0, 1.0],
    e: [0.0, 0.0, 0.0, 1.0],
    new_f: [true, false, true, true],
    order: 3,
};

/// The implicit methods on offer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Rodas3, linearly implicit: order 3, L-stable, stiffly accurate; one Jacobian and three
    /// residuals per accepted step.
    Rodas3,
    /// Backward Euler: order 1, L-stable.
    BackwardEuler,
    /// Alexander's 2-stage SDIRK, γ = 1 − 1/√2: order 2, L-stable, stiffly accurate.
    Sdirk2,
    /// Alexander's 3-stage SDIRK, γ ≈ 0.4358665: order 3, L-stable, stiffly accurate.
    Sdirk3,
}

impl Method {
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "backward_euler" => Some(Method::BackwardEuler),
            "sdirk2" => Some(Method::Sdirk2),
            "sdirk3" => Some(Method::Sdirk3),
            "rodas3" => Some(Method::Rodas3),
            _ => None,
        }
    }

    /// The name `by_name` takes (the `method` keyword of `Model` and `Batch`).
    pub const fn name(&self) -> &'static str {
        match self {
            Method::BackwardEuler => "backward_euler",
            Method::Sdirk2 => "sdirk2",
            Method::Sdirk3 => "sdirk3",
            Method::Rodas3 => "rodas3",
        }
    }

    /// The classical order of the method.
    pub fn order(&self) -> u32 {
        match self.tableau() {
            Some(t) => t.order,
            None => RODAS3.order,
        }
    }

    /// The SDIRK tableau (`None` for the Rosenbrock method).
    pub fn tableau(&self) -> Option<Tableau> {
        Some(match self {
            Method::Rodas3 => return None,
            Method::BackwardEuler => Tableau {
                stages: 1,
                a: [[1.0, 0.0, 0.0], [0.0; 3], [0.0; 3]],
                gamma: 1.0,
                order: 1,
                name: self.name(),
            },
            Method::Sdirk2 => {
                let g = 1.0 - std::f64::consts::FRAC_1_SQRT_2;
                Tableau {
                    stages: 2,
                    a: [[g, 0.0, 0.0], [1.0 - g, g, 0.0], [0.0; 3]],
                    gamma: g,
                    order: 2,
                    name: self.name(),
                }
            }
            Method::Sdirk3 => {
                // Alexander (1977), Hairer & Wanner Table IV.6.5: γ is the root of
                // x³ − 3x² + 3x/2 − 1/6 = 0 in (1/6, 1/2).
                let g = 0.435_866_521_508_459;
                let b1 = -(6.0 * g * g - 16.0 * g + 1.0) / 4.0;
                let b2 = (6.0 * g * g - 20.0 * g + 5.0) / 4.0;
                Tableau {
                    stages: 3,
                    a: [[g, 0.0, 0.0], [(1.0 - g) / 2.0, g, 0.0], [b1, b2, g]],
                    gamma: g,
                    order: 3,
                    name: self.name(),
                }
            }
        })
    }
}

/// Integrator settings. Defaults: SDIRK3, 10 ms steps (one per 10 ms control step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorOptions {
    pub method: Method,
    /// Largest step h (s). Default 0.01 s: over 5 s of the LQR closed loops θ stays within
    /// 2.1e-4° of Radau at rtol 1e-10 (docs/model.md, accuracy table).
    pub max_step: f64,
    /// Newton tolerance on the scaled stage increment (default 1e-8: θ to 1e-8 rad,
    /// θ̇ to 1e-7 rad/s, l_m to 1e-8 l_m0, a to 1e-8; 1e-9 gives the same accuracy against Radau
    /// at 25% more residual evaluations).
    pub newton_tol: f64,
    /// Newton iterations per stage before the step is split (default 12).
    pub max_newton: usize,
    /// Largest number of recursive halvings of a failing step (default 10).
    pub max_split: u32,
    /// Rosenbrock only: largest accepted local error estimate of a step, in the scaled max norm of
    /// the Newton tolerance (θ in rad, θ̇ in 10 rad/s, l_m in l_m0, a); larger splits the step
    /// (default 1e-5).
    pub local_tol: f64,
}

impl IntegratorOptions {
    /// The defaults, as a constant (the bindings' keyword defaults read it).
    pub const DEFAULT: IntegratorOptions = IntegratorOptions {
        method: Method::Sdirk3,
        max_step: 0.01,
        newton_tol: 1e-8,
        max_newton: 12,
        max_split: 10,
        local_tol: 1e-5,
    };
}

impl Default for IntegratorOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Work counters, summed over steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepStats {
    pub steps: u64,
    pub residuals: u64,
    pub jacobians: u64,
    pub splits: u64,
    /// Steps whose Newton iteration failed even at the smallest split; the state was held.
    pub failures: u64,
    /// Post-step projections onto a ∈ [0, 1] or l_m ≥ MIN_FIBER_RATIO l_m0.
    pub projections: u64,
}

/// Integration state carried between steps: y and the last stage derivative (Newton's start).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integrand<const N: usize> {
    pub y: SVector<f64, N>,
    pub k: SVector<f64, N>,
}

impl<const N: usize> Integrand<N> {
    pub fn new(y: SVector<f64, N>) -> Self {
        let mut k = SVector::zeros();
        k[THETA] = y[OMEGA];
        Integrand { y, k }
    }
}

impl<const M: usize, const N: usize> Model<M, N>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    fn newton_scale(&self) -> SVector<f64, N> {
        let mut s = SVector::<f64, N>::repeat(1.0);
        s[OMEGA] = 10.0;
        for i in 0..M {
            s[fiber::<M>(i)] = self.units[i].p.lm0;
        }
        s
    }

    /// One Rodas3 step of size h from `z`, or `None` when the linear system is singular, the
    /// result is not finite, or (with `check_error`) the local error estimate exceeds
    /// `opts.local_tol`.
    ///
    /// With z = (y, K) and J = [[0, I], [F_y, F_K]], stage i of H&W's eq. 4.7' splits into
    /// U_y = hγ (U_K + b) and (F_K + hγ F_y) U_K = −F(K_i, y_i) − hγ F_y b, where
    /// b = K_i + Σ_j (c_ij/h) U_y,j and (K_i, y_i) = (K, y) + Σ_j a_ij (U_K,j, U_y,j).
    fn try_rosenbrock(
        &self,
        z: &Integrand<N>,
        u: &SVector<f64, M>,
        td: f64,
        h: f64,
        check_error: bool,
        opts: &IntegratorOptions,
        stats: &mut StepStats,
    ) -> Option<Integrand<N>> {
        let tab = &RODAS3;
        let hg = h * tab.gamma;
        stats.jacobians += 1;
        stats.residuals += 1;
        let mut k0 = z.k;
        let mut r = self.residual_jacobian(&k0, &z.y, u, td, Branch::Auto);
        self.consistent_rates(&mut k0, &mut r.f);
        let lu = (r.f_k + r.f_y * hg).lu();
        let mut uy = [SVector::<f64, N>::zeros(); 4];
        let mut uk = [SVector::<f64, N>::zeros(); 4];
        let mut f = r.f;
        for i in 0..tab.stages {
            let mut yi = z.y;
            let mut ki = k0;
            let mut b = SVector::<f64, N>::zeros();
            for j in 0..i {
                yi += uy[j] * tab.a[i][j];
                ki += uk[j] * tab.a[i][j];
                b += uy[j] * (tab.c[i][j] / h);
            }
            b += ki;
            if i > 0 && tab.new_f[i] {
                stats.residuals += 1;
                f = self.residual(&ki, &yi, u, td);
            }
            let rhs = -(f + r.f_y * (b * hg));
            uk[i] = lu.solve(&rhs)?;
            uy[i] = (uk[i] + b) * hg;
        }
        let mut next = *z;
        next.k = k0;
        let mut err = SVector::<f64, N>::zeros();
        for i in 0..tab.stages {
            next.y += uy[i] * tab.m[i];
            next.k += uk[i] * tab.m[i];
            err += uy[i] * tab.e[i];
        }
        let err = err.component_div(&self.newton_scale()).amax();
        if (check_error && (err > opts.local_tol || err.is_nan()))
            || !next.y.iter().chain(next.k.iter()).all(|v| v.is_finite())
        {
            return None;
        }
        Some(next)
    }

    /// One SDIRK step of size h from `z` (or a Rosenbrock step, for Rodas3), or `None` when
    /// Newton does not converge.
    fn try_step(
        &self,
        z: &Integrand<N>,
        u: &SVector<f64, M>,
        td: f64,
        h: f64,
        depth: u32,
        opts: &IntegratorOptions,
        stats: &mut StepStats,
    ) -> Option<Integrand<N>> {
        let Some(tab) = opts.method.tableau() else {
            // At the deepest split the error estimate no longer rejects a (finite) step.
            return self.try_rosenbrock(z, u, td, h, depth < opts.max_split, opts, stats);
        };
        let hg = h * tab.gamma;
        let tol_inv = self.newton_scale().map(|s| 1.0 / (s * opts.newton_tol));
        let jac = |k: &SVector<f64, N>, y: &SVector<f64, N>, stats: &mut StepStats| {
            stats.jacobians += 1;
            let r = self.residual_jacobian(k, y, u, td, Branch::Auto);
            (r.f_k + r.f_y * hg).lu()
        };
        let mut lu = jac(&z.k, &z.y, stats);
        let mut ks = [SVector::<f64, N>::zeros(); 3];
        let mut k = z.k;
        let mut y_stage = z.y;
        for i in 0..tab.stages {
            let mut base = z.y;
            for (j, kj) in ks.iter().enumerate().take(i) {
                base += kj * (h * tab.a[i][j]);
            }
            let mut prev = f64::INFINITY;
            let mut converged = false;
            for it in 0..opts.max_newton {
                y_stage = base + k * hg;
                stats.residuals += 1;
                let f = self.residual(&k, &y_stage, u, td);
                let dk = lu.solve(&(-f))?;
                k += dk;
                let norm = (dk * hg).component_mul(&tol_inv).amax();
                if !norm.is_finite() {
                    return None;
                }
                if norm <= 1.0 {
                    converged = true;
                    break;
                }
                // Refresh the iteration matrix when simplified Newton contracts slowly.
                if it > 0 && norm > 0.25 * prev {
                    lu = jac(&k, &(base + k * hg), stats);
                }
                prev = norm;
            }
            if !converged {
                return None;
            }
            y_stage = base + k * hg;
            ks[i] = k;
        }
        // Stiffly accurate: y_{n+1} is the last stage value.
        Some(Integrand { y: y_stage, k })
    }

    fn step_recursive(
        &self,
        z: &Integrand<N>,
        u: &SVector<f64, M>,
        td: f64,
        h: f64,
        depth: u32,
        opts: &IntegratorOptions,
        stats: &mut StepStats,
    ) -> Option<Integrand<N>> {
        if let Some(next) = self.try_step(z, u, td, h, depth, opts, stats) {
            return Some(next);
        }
        if depth >= opts.max_split {
            return None;
        }
        stats.splits += 1;
        let mid = self.step_recursive(z, u, td, 0.5 * h, depth + 1, opts, stats)?;
        self.step_recursive(&mid, u, td, 0.5 * h, depth + 1, opts, stats)
    }

    /// Project onto the admissible set; returns whether anything moved.
    fn project(&self, z: &mut Integrand<N>) -> bool {
        let mut moved = false;
        for i in 0..M {
            let (li, ai) = (fiber::<M>(i), act::<M>(i));
            let floor = MIN_FIBER_RATIO * self.units[i].p.lm0;
            if z.y[li] < floor {
                z.y[li] = floor;
                z.k[li] = 0.0;
                moved = true;
            }
            let a = z.y[ai].clamp(0.0, 1.0);
            if a != z.y[ai] {
                z.y[ai] = a;
                z.k[ai] = 0.0;
                moved = true;
            }
        }
        moved
    }

    /// Advance `z` by `dt` seconds at constant excitation `u` (clipped to [0, 1] by the caller)
    /// and disturbance torque `td`, in ⌈dt / max_step⌉ equal steps.
    pub fn advance(
        &self,
        z: &mut Integrand<N>,
        u: &SVector<f64, M>,
        td: f64,
        dt: f64,
        opts: &IntegratorOptions,
        stats: &mut StepStats,
    ) {
        let n = (dt / opts.max_step - 1e-9).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            stats.steps += 1;
            match self.step_recursive(z, u, td, h, 0, opts, stats) {
                Some(next) => *z = next,
                None => {
                    // Hold the state; restart from consistent rates next time.
                    stats.failures += 1;
                    *z = self.integrand(z.y, opts);
                }
            }
            if self.project(z) {
                stats.projections += 1;
            }
        }
    }
}
