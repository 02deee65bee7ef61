//! Each method's order on the Prothero–Robinson problem (`solve::ProtheroRobinson`), whose
//! solution y = sin t is known: the least-squares slope of log(max error over [0, 1]) against
//! log h, within ±0.3 of the expected order.
//!
//! - Non-stiff regime (λ = −1, |λ h| ≤ 0.1): every method shows its classical order (backward
//!   Euler 1, SDIRK2 2, SDIRK3 3, Rodas3 3).
//! - Stiff regime (λ = −10⁴, |λ h| ≥ 125): order reduction (Prothero & Robinson 1974; Hairer &
//!   Wanner II, §IV.15). For |hλ| ≫ 1 the global error of these stiffly accurate methods behaves
//!   like h^q / |λ| with q the stage order (the largest q with Σ_j a_ij c_j^(k−1) = c_i^k / k for
//!   all k ≤ q), which is 1 for all four: an SDIRK's first stage has a_11 = c_1 = γ and fails
//!   k = 2 (γ² ≠ γ²/2), and Rodas3's stages are likewise first-order accurate. So every slope is
//!   1, and the error carries the factor 1/|λ|: backward Euler's is h |g''| / (2 |λ|) to first
//!   order, so the error is asserted below h/|λ|.

use swaygym::solve::{advance, start, IntegratorOptions, Method, ProtheroRobinson, StepStats};

const T_END: f64 = 1.0;

/// max_n |y_1(t_n) − sin t_n| over the 1/h steps of size h that reach t = 1.
fn error(method: Method, lambda: f64, h: f64) -> f64 {
    let sys = ProtheroRobinson { lambda };
    let opts = IntegratorOptions {
        method,
        max_step: h,
        newton_tol: 1e-14,
        max_newton: 50,
        max_split: 0,
        // No step-size control: every step is taken at h.
        local_tol: f64::INFINITY,
    };
    let mut z = start(&sys, ProtheroRobinson::exact(0.0), &opts);
    let mut stats = StepStats::default();
    let n = (T_END / h).round() as usize;
    let mut err: f64 = 0.0;
    for i in 1..=n {
        advance(&sys, &mut z, &(), h, &opts, &mut stats);
        err = err.max((z.y[1] - ProtheroRobinson::exact(i as f64 * h)[1]).abs());
    }
    assert_eq!(stats.failures, 0, "{method:?} at h = {h}");
    assert_eq!(stats.steps, n as u64);
    err
}

/// Least-squares slope of log error against log h.
fn slope(method: Method, lambda: f64, hs: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = hs
        .iter()
        .map(|&h| (h.ln(), error(method, lambda, h).ln()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

const METHODS: [Method; 4] = [
    Method::BackwardEuler,
    Method::Sdirk2,
    Method::Sdirk3,
    Method::Rodas3,
];

#[test]
fn non_stiff_slopes_are_the_classical_orders() {
    let hs = [0.1, 0.05, 0.025, 0.0125];
    for m in METHODS {
        let p = slope(m, -1.0, &hs);
        println!("{m:?}: non-stiff slope {p:.3}");
        assert!((p - m.order() as f64).abs() <= 0.3, "{m:?}: slope {p}");
    }
}

/// The stage order of every method here, which bounds its order in the stiff regime.
const STAGE_ORDER: f64 = 1.0;

#[test]
fn stiff_slopes_reduce_to_the_stage_order_with_a_one_over_lambda_error() {
    let (lambda, hs) = (-1e4, [0.1, 0.05, 0.025, 0.0125]);
    for m in METHODS {
        let p = slope(m, lambda, &hs);
        println!("{m:?}: stiff slope {p:.3}");
        assert!((p - STAGE_ORDER).abs() <= 0.3, "{m:?}: slope {p}");
        for h in hs {
            let e = error(m, lambda, h);
            assert!(e < h / lambda.abs(), "{m:?} at h = {h}: error {e}");
        }
    }
}
