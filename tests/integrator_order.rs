//! Observed order of convergence of each `solve::Method` on a smooth problem, against the
//! method's theoretical order (backward Euler 1, SDIRK2 2, SDIRK3 3, Rodas3 3).
//!
//! The problem is the SOL model started 0.002 rad off its a = 0.2 equilibrium under a constant
//! excitation that keeps u − a of one sign (so eq. 4.15 never switches branch), over 0.1 s. Along
//! the whole run the test checks that the solution stays on one smooth piece of every curve: the
//! fibre velocity keeps its sign (eq. 4.12's kink at l̇_m = 0), the tendon stays on its toe
//! (0 < ε < ε_t), the fibre stays between the force-length zero and l_m0 (no passive force).
//!
//! With the final states y_h at step sizes h, h/2, h/4, h/8, the observed order is
//! log2(|y_h − y_{h/2}| / |y_{h/2} − y_{h/4}|) (and the same one level down), in the max norm of
//! the state scaled by (1 rad, 10 rad/s, l_m0, 1).

use nalgebra::SVector;
use swaygym::model::{act, fiber, Model, THETA};
use swaygym::model::{ModelConfig, ModelSize, Variant};
use swaygym::solve::{IntegratorOptions, Method, StepStats};

const HORIZON: f64 = 0.1;
/// Coarsest step: 40 steps over the horizon. h·|λ| ≤ 0.16 for the fastest mode (activation,
/// λ = −62.5 1/s), so h, h/2, h/4, h/8 are in the asymptotic regime, while the smallest
/// difference (SDIRK3, ≈ 1e-9) stays far above the Newton and round-off noise (≈ 1e-13).
const H: f64 = 0.0025;
const TOLERANCE: f64 = 0.3;

struct Run {
    y: SVector<f64, 4>,
    stats: StepStats,
}

/// Integrate from `y0` at constant excitation `u` with fixed step `h`, one `advance` call per
/// step, checking after every step that the solution stays on the smooth pieces. `v_sign` is the
/// sign the fibre velocity must keep, `activating` whether u > a must hold throughout.
fn run(
    m: &Model<1, 4>,
    y0: SVector<f64, 4>,
    u: f64,
    h: f64,
    method: Method,
    v_sign: f64,
    activating: bool,
    newton_tol: f64,
) -> Run {
    let opts = IntegratorOptions {
        method,
        max_step: h,
        newton_tol,
        ..Default::default()
    };
    let unit = &m.units[0];
    let p = &unit.p;
    let eps_t = p.toe_ratio * p.eps0;
    let (l, a) = (fiber::<1>(0), act::<1>(0));
    let uu = SVector::<f64, 1>::new(u);
    let mut z = m.integrand(y0, &opts);
    let mut stats = StepStats::default();
    let n = (HORIZON / h).round() as usize;
    assert!((n as f64 * h - HORIZON).abs() < 1e-12);
    for step in 0..n {
        m.advance(&mut z, &uu, 0.0, h, &opts, &mut stats);
        let y = z.y;
        // The method is stiffly accurate, so z.k is the stage derivative at y: its fibre entry is
        // the fibre velocity at y (exactly for SDIRK's Newton, to the method's order for the
        // linearly implicit Rodas3). Check it against the fibre balance before relying on it.
        let e = unit.eval(y[THETA], y[l], z.k[l], y[a]);
        let balance_tol = if method.tableau().is_some() {
            1e-9
        } else {
            1e-5
        };
        assert!(
            e.residual.abs() < balance_tol,
            "step {step}: balance residual {}",
            e.residual
        );
        let eps = e.tendon_length / p.lt0 - 1.0;
        let ln = y[l] / p.lm0;
        let fl = unit.force_length.eval(ln).0;
        assert!(
            z.k[l] * v_sign > 0.0,
            "step {step}: l̇_m = {} changed sign",
            z.k[l]
        );
        assert!(
            eps > 0.0 && eps < eps_t,
            "step {step}: tendon strain {eps} left the toe"
        );
        assert!(
            ln < 1.0 && fl > 0.0,
            "step {step}: l_m = {ln} l_m0 left (f_l zero, 1)"
        );
        assert!(
            (u > y[a]) == activating,
            "step {step}: u − a changed sign (a = {})",
            y[a]
        );
    }
    Run { y: z.y, stats }
}

fn observed_orders(
    m: &Model<1, 4>,
    y0: SVector<f64, 4>,
    u: f64,
    method: Method,
    v_sign: f64,
) -> [f64; 2] {
    let lm0 = m.units[0].p.lm0;
    let scale = SVector::<f64, 4>::new(1.0, 10.0, lm0, 1.0);
    let activating = u > y0[act::<1>(0)];
    let runs: Vec<Run> = (0..4)
        .map(|k| {
            run(
                m,
                y0,
                u,
                H / f64::from(1u32 << k),
                method,
                v_sign,
                activating,
                1e-12,
            )
        })
        .collect();
    // Newton and round-off noise at the finest step: the same run with a 100× tighter tolerance.
    let tight = run(m, y0, u, H / 8.0, method, v_sign, activating, 1e-14);
    let noise = (runs[3].y - tight.y).component_div(&scale).amax();
    for r in &runs {
        // Fixed steps throughout: no split, no failure, no projection.
        assert_eq!(r.stats.failures, 0, "{method:?}: {:?}", r.stats);
        assert_eq!(r.stats.splits, 0, "{method:?}: {:?}", r.stats);
        assert_eq!(r.stats.projections, 0, "{method:?}: {:?}", r.stats);
    }
    let d: Vec<f64> = (0..3)
        .map(|k| (runs[k].y - runs[k + 1].y).component_div(&scale).amax())
        .collect();
    // The differences are far above the Newton and round-off noise.
    assert!(
        d[2] > 1e3 * noise,
        "{method:?}: differences {d:?} too close to the noise {noise:e} to measure an order"
    );
    let orders = [(d[0] / d[1]).log2(), (d[1] / d[2]).log2()];
    eprintln!(
        "{method:?}, u = {u}: differences {:.3e} {:.3e} {:.3e} (noise {noise:.1e}), \
         observed orders {:.3} {:.3}",
        d[0], d[1], d[2], orders[0], orders[1]
    );
    orders
}

fn check(method: Method, expected: u32) {
    assert_eq!(method.order(), expected);
    let m = ModelConfig::new(Variant::Sol).build_single().unwrap();
    let e = m.equilibrium(0.2).unwrap();
    // Leaning back 0.002 rad slackens the tendon a little: the fibre shortens from the start, and
    // the rising activation (u = 0.3 > a) keeps it shortening.
    // Leaning forward 0.002 rad under u = 0.1 < a lengthens it throughout.
    for (dtheta, u, v_sign) in [(-0.002, 0.3, -1.0), (0.002, 0.1, 1.0)] {
        let mut y0 = e.state;
        y0[THETA] += dtheta;
        let orders = observed_orders(&m, y0, u, method, v_sign);
        for p in orders {
            assert!(
                (p - f64::from(expected)).abs() <= TOLERANCE,
                "{method:?} (u = {u}): observed order {p:.3}, expected {expected} ± {TOLERANCE}"
            );
        }
    }
}

#[test]
fn backward_euler_is_first_order() {
    check(Method::BackwardEuler, 1);
}

#[test]
fn sdirk2_is_second_order() {
    check(Method::Sdirk2, 2);
}

#[test]
fn sdirk3_is_third_order() {
    check(Method::Sdirk3, 3);
}

#[test]
fn rodas3_is_third_order() {
    check(Method::Rodas3, 3);
}
