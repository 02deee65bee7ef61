//! The analytic Jacobians of `Model::residual_jacobian` and the linearisation `Model::linearize`
//! against finite differences of `Model::residual` and `Model::derivatives`, and the fibre-velocity
//! root of the muscle unit against the balance residual it is meant to zero.
//!
//! Random states are drawn (ChaCha8, fixed seeds) away from every kink of the piecewise curves:
//! the force-velocity kink at l̇_m = 0, the tendon slack point ε = 0 and toe end ε = ε_t, the
//! passive-force onset at l_m = l_m0, the force-length zero crossing (≈ 0.4535 l_m0), the
//! pennation clamp at l_m sin α_max = l_m0 sin α_0, and the activation branch switch at u = a.
//! Between kinks every function is smooth, so central differences are accurate to O(h²).

use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use swaygym::model::{act, fiber, Model, OMEGA, THETA};
use swaygym::model::{ModelConfig, ModelSize, Variant};
use swaygym::muscle::Branch;
use swaygym::muscle::MuscleTendonUnit;

/// Relative step of the finite differences, in units of each variable's scale.
const H_RESIDUAL: f64 = 1e-6;
/// `derivatives` solves the fibre balance iteratively (|R| < 1e-14), so its differences use a
/// larger step to keep that solver's noise far below the tolerance.
const H_DERIVATIVES: f64 = 1e-5;
/// Step of the fourth-order differences of `derivatives` at random states.
const H_RANDOM_LINEARIZE: f64 = 1e-4;
/// Tolerance: |analytic − FD| ≤ RTOL |analytic| + ATOL_ROW × (largest scaled entry of the row) /
/// scale of the column.
const RTOL: f64 = 1e-6;
const ATOL_ROW: f64 = 1e-8;

/// Zero crossing of the force-length curve below optimal length (l̃ where f_l turns to 0),
/// located by bisection on the sign of f_l.
fn force_length_zero(unit: &MuscleTendonUnit) -> f64 {
    let fl = |l: f64| unit.force_length.eval(l).0;
    let (mut lo, mut hi) = (0.3, 1.0);
    assert_eq!(fl(lo), 0.0);
    assert!(fl(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if fl(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Which pieces of the piecewise curves a unit's evaluation lies on (for coverage checks).
#[derive(Debug, Default, Clone, Copy)]
struct Coverage {
    samples: usize,
    slack: usize,
    toe: usize,
    linear: usize,
    passive: usize,
    no_active: usize,
    shortening: usize,
    lengthening: usize,
    activating: usize,
    deactivating: usize,
}

impl Coverage {
    fn assert_all_pieces(&self, name: &str) {
        // f_l = 0 holds only on [0.4, 0.4535) l_m0 less the margins: about 1.5 % of the box.
        let min = self.samples / 200;
        for (piece, n) in [
            ("slack tendon", self.slack),
            ("tendon toe", self.toe),
            ("tendon linear", self.linear),
            ("passive force on", self.passive),
            ("f_l = 0", self.no_active),
            ("shortening", self.shortening),
            ("lengthening", self.lengthening),
            ("activating", self.activating),
            ("deactivating", self.deactivating),
        ] {
            assert!(
                n >= min,
                "{name}: only {n} of {} unit samples on the piece \"{piece}\"",
                self.samples
            );
        }
    }
}

/// Whether (θ, l_m, l̇_m, a, u) of one unit is at least a margin away from every kink, with the
/// margins far larger than any finite-difference step moves the arguments (≤ 1e-5 relative).
fn away_from_kinks(
    unit: &MuscleTendonUnit,
    theta: f64,
    lm: f64,
    v: f64,
    a: f64,
    u: f64,
    check_v: bool,
    check_u: bool,
    cov: &mut Coverage,
) -> bool {
    let p = &unit.p;
    let ln = lm / p.lm0;
    let e = unit.eval(theta, lm, v, a);
    let eps = e.tendon_length / p.lt0 - 1.0;
    let eps_t = p.toe_ratio * p.eps0;
    let pennation_clamp = p.alpha0.sin() / unit.max_pennation.sin();
    let fl0 = force_length_zero(unit);
    let ok = (!check_v || v.abs() > 0.01 * unit.vmax_abs)
        && eps.abs() > 1e-3
        && (eps - eps_t).abs() > 1e-3
        && (ln - 1.0).abs() > 1e-2
        && (ln - fl0).abs() > 1e-2
        && (ln - pennation_clamp).abs() > 1e-2
        && (!check_u || (u - a).abs() > 1e-3);
    if ok {
        cov.samples += 1;
        if eps < 0.0 {
            cov.slack += 1;
        } else if eps < eps_t {
            cov.toe += 1;
        } else {
            cov.linear += 1;
        }
        if ln > 1.0 {
            cov.passive += 1;
        }
        if ln < fl0 {
            cov.no_active += 1;
        }
        if v < 0.0 {
            cov.shortening += 1;
        } else {
            cov.lengthening += 1;
        }
        if u > a {
            cov.activating += 1;
        } else {
            cov.deactivating += 1;
        }
    }
    ok
}

/// Scales of y and of ẏ: θ and θ̇ in rad(/s), fibre lengths in l_m0, fibre velocities in l̇_max,
/// activations and their rates in 1.
fn scales<const M: usize, const N: usize>(
    m: &Model<M, N>,
) -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, M>) {
    let mut sy = SVector::<f64, N>::repeat(1.0);
    let mut sk = SVector::<f64, N>::repeat(1.0);
    for i in 0..M {
        sy[fiber::<M>(i)] = m.units[i].p.lm0;
        sk[fiber::<M>(i)] = m.units[i].vmax_abs;
    }
    (sy, sk, SVector::<f64, M>::repeat(1.0))
}

/// A state, state derivative, excitation and disturbance torque drawn uniformly over the
/// admissible box, rejected until every unit is away from every kink.
fn sample_point<const M: usize, const N: usize>(
    m: &Model<M, N>,
    rng: &mut ChaCha8Rng,
    cov: &mut Coverage,
) -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, M>, f64) {
    loop {
        let mut y = SVector::<f64, N>::zeros();
        let mut k = SVector::<f64, N>::zeros();
        let mut u = SVector::<f64, M>::zeros();
        y[THETA] = rng.random_range(-0.2..0.4);
        y[OMEGA] = rng.random_range(-3.0..3.0);
        k[THETA] = rng.random_range(-3.0..3.0);
        k[OMEGA] = rng.random_range(-50.0..50.0);
        for i in 0..M {
            let unit = &m.units[i];
            y[fiber::<M>(i)] = rng.random_range(0.4..1.8) * unit.p.lm0;
            y[act::<M>(i)] = rng.random_range(0.0..1.0);
            u[i] = rng.random_range(0.0..1.0);
            // |l̇_m| log-uniform over [0.01, 3] l̇_max, either sign.
            let speed = 10f64.powf(rng.random_range(-2.0..0.5)) * unit.vmax_abs;
            k[fiber::<M>(i)] = if rng.random_bool(0.5) { speed } else { -speed };
            k[act::<M>(i)] = rng.random_range(-50.0..50.0);
        }
        let td = rng.random_range(-5.0..5.0);
        let mut trial = *cov;
        let ok = (0..M).all(|i| {
            away_from_kinks(
                &m.units[i],
                y[THETA],
                y[fiber::<M>(i)],
                k[fiber::<M>(i)],
                y[act::<M>(i)],
                u[i],
                true,
                true,
                &mut trial,
            )
        });
        if ok {
            *cov = trial;
            return (k, y, u, td);
        }
    }
}

/// Central difference of `f` along each column direction `e_j`, with step `h × scale_j`.
fn central<const R: usize, const C: usize>(
    scale: &SVector<f64, C>,
    h: f64,
    f: impl Fn(usize, f64) -> SVector<f64, R>,
) -> SMatrix<f64, R, C> {
    let mut d = SMatrix::<f64, R, C>::zeros();
    for j in 0..C {
        let hj = h * scale[j];
        d.set_column(j, &((f(j, hj) - f(j, -hj)) / (2.0 * hj)));
    }
    d
}

/// Second-order one-sided difference along e_j on the side `sign` (±1).
fn one_sided<const R: usize>(
    h: f64,
    sign: f64,
    f: impl Fn(f64) -> SVector<f64, R>,
) -> SVector<f64, R> {
    let s = sign * h;
    (f(2.0 * s) * -1.0 + f(s) * 4.0 - f(0.0) * 3.0) / (2.0 * s)
}

/// Largest violation ratio |a − d| / (RTOL |a| + ATOL_ROW row_ref / scale_j) over all entries
/// (≤ 1 passes), with the entry where it occurs.
fn worst_ratio<const R: usize, const C: usize>(
    analytic: &SMatrix<f64, R, C>,
    fd: &SMatrix<f64, R, C>,
    col_scale: &SVector<f64, C>,
    row_ref: &SVector<f64, R>,
) -> (f64, usize, usize) {
    let mut worst = (0.0, 0, 0);
    for i in 0..R {
        for j in 0..C {
            let (a, d) = (analytic[(i, j)], fd[(i, j)]);
            assert!(
                a.is_finite() && d.is_finite(),
                "entry ({i}, {j}): {a} vs {d}"
            );
            let tol = RTOL * a.abs().max(d.abs()) + ATOL_ROW * row_ref[i] / col_scale[j];
            let r = if tol > 0.0 {
                (a - d).abs() / tol
            } else if a == d {
                0.0
            } else {
                f64::INFINITY
            };
            if r > worst.0 {
                worst = (r, i, j);
            }
        }
    }
    worst
}

/// Largest scaled entry max_j |J_ij| s_j of each row, over several Jacobian blocks.
fn row_reference<const R: usize, const C1: usize, const C2: usize, const C3: usize>(
    a: (&SMatrix<f64, R, C1>, &SVector<f64, C1>),
    b: (&SMatrix<f64, R, C2>, &SVector<f64, C2>),
    c: (&SMatrix<f64, R, C3>, &SVector<f64, C3>),
) -> SVector<f64, R> {
    let mut r = SVector::<f64, R>::zeros();
    for i in 0..R {
        let mut m: f64 = 0.0;
        for j in 0..C1 {
            m = m.max(a.0[(i, j)].abs() * a.1[j]);
        }
        for j in 0..C2 {
            m = m.max(b.0[(i, j)].abs() * b.1[j]);
        }
        for j in 0..C3 {
            m = m.max(c.0[(i, j)].abs() * c.1[j]);
        }
        r[i] = m;
    }
    r
}

fn check_residual_jacobian<const M: usize, const N: usize>(
    name: &str,
    m: &Model<M, N>,
    seed: u64,
    samples: usize,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (sy, sk, su) = scales(m);
    let mut cov = Coverage::default();
    let mut worst: f64 = 0.0;
    for _ in 0..samples {
        let (k, y, u, td) = sample_point(m, &mut rng, &mut cov);
        let r = m.residual_jacobian(&k, &y, &u, td, Branch::Auto);
        // The residual returned with the Jacobians is the residual.
        let f = m.residual(&k, &y, &u, td);
        assert_eq!(
            r.f, f,
            "{name}: residual_jacobian's f differs from residual"
        );

        let fd_k = central(&sk, H_RESIDUAL, |j, h| {
            let mut kk = k;
            kk[j] += h;
            m.residual(&kk, &y, &u, td)
        });
        let fd_y = central(&sy, H_RESIDUAL, |j, h| {
            let mut yy = y;
            yy[j] += h;
            m.residual(&k, &yy, &u, td)
        });
        let fd_u = central(&su, H_RESIDUAL, |j, h| {
            let mut uu = u;
            uu[j] += h;
            m.residual(&k, &y, &uu, td)
        });
        let rows = row_reference((&r.f_k, &sk), (&r.f_y, &sy), (&r.f_u, &su));
        for (block, (ratio, i, j)) in [
            ("F_K", worst_ratio(&r.f_k, &fd_k, &sk, &rows)),
            ("F_y", worst_ratio(&r.f_y, &fd_y, &sy, &rows)),
            ("F_u", worst_ratio(&r.f_u, &fd_u, &su, &rows)),
        ] {
            let (an, fd) = match block {
                "F_K" => (r.f_k[(i, j)], fd_k[(i, j)]),
                "F_y" => (r.f_y[(i, j)], fd_y[(i, j)]),
                _ => (r.f_u[(i, j)], fd_u[(i, j)]),
            };
            assert!(
                ratio <= 1.0,
                "{name}: {block}[({i}, {j})] analytic {an:e} vs central difference {fd:e} \
                 (ratio to tolerance {ratio:.3}) at y = {:?}, ẏ = {:?}, u = {:?}, td = {td}",
                y.as_slice(),
                k.as_slice(),
                u.as_slice()
            );
            worst = worst.max(ratio);
        }
        // The branch argument only matters where u = a: here every u ≠ a.
        for br in [Branch::Activation, Branch::Deactivation] {
            let rb = m.residual_jacobian(&k, &y, &u, td, br);
            assert_eq!(rb.f_y, r.f_y, "{name}: {br:?} changed F_y at u ≠ a");
            assert_eq!(rb.f_u, r.f_u, "{name}: {br:?} changed F_u at u ≠ a");
        }
    }
    cov.assert_all_pieces(name);
    eprintln!("{name}: {samples} samples, worst error/tolerance = {worst:.3e}, {cov:?}");
}

#[test]
fn sol_residual_jacobian_matches_central_differences() {
    let m = ModelConfig::new(Variant::Sol).build_single().unwrap();
    check_residual_jacobian("SOL", &m, 1, 3000);
}

#[test]
fn mg_residual_jacobian_matches_central_differences() {
    let m = ModelConfig::new(Variant::Mg).build_single().unwrap();
    check_residual_jacobian("MG", &m, 2, 1000);
}

#[test]
fn pair_residual_jacobian_matches_central_differences() {
    let m = ModelConfig::new(Variant::MgSol).build_pair().unwrap();
    check_residual_jacobian("MG+SOL", &m, 3, 3000);
}

#[test]
fn residual_jacobian_without_fiber_damping_matches_central_differences() {
    let mut c = ModelConfig::new(Variant::MgSol);
    c.set("fiber_damping", 0.0).unwrap();
    let m = c.build_pair().unwrap();
    check_residual_jacobian("MG+SOL, β = 0", &m, 4, 1000);
}

/// 1/τ of eq. 4.15 on each branch, written out independently of `activation_rate`.
fn inv_tau(unit: &MuscleTendonUnit, a: f64, activating: bool) -> f64 {
    if activating {
        1.0 / (unit.p.tau_a * (0.5 + 1.5 * a))
    } else {
        (0.5 + 1.5 * a) / unit.p.tau_d
    }
}

/// At u = a exactly the activation row has a kink in a and in u. `Branch::Activation` must give
/// the one-sided derivatives from the side u > a, `Branch::Deactivation` those from u < a, and
/// `Branch::Auto` (which eq. 4.15 puts on the deactivation side at u = a) the latter.
/// Analytically ∂F_a/∂a = 1/τ and ∂F_a/∂u = −1/τ there, with τ of the chosen branch.
#[test]
fn activation_branch_jacobian_at_u_equals_a() {
    let m = ModelConfig::new(Variant::MgSol).build_pair().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut cov = Coverage::default();
    for _ in 0..500 {
        let (k, y, _, td) = sample_point(&m, &mut rng, &mut cov);
        let u = SVector::<f64, 2>::new(y[act::<2>(0)], y[act::<2>(1)]);
        for i in 0..2 {
            let ai = act::<2>(i);
            let a = y[ai];
            let fa = |da: f64, du: f64| {
                let mut yy = y;
                yy[ai] += da;
                let mut uu = u;
                uu[i] += du;
                m.residual(&k, &yy, &uu, td)
            };
            let h = H_RESIDUAL;
            // u > a: a below u, or u above a.
            let da_act = one_sided(h, -1.0, |s| fa(s, 0.0))[ai];
            let du_act = one_sided(h, 1.0, |s| fa(0.0, s))[ai];
            // u < a.
            let da_deact = one_sided(h, 1.0, |s| fa(s, 0.0))[ai];
            let du_deact = one_sided(h, -1.0, |s| fa(0.0, s))[ai];
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-6 * x.abs().max(y.abs());
            for (br, da, du, activating) in [
                (Branch::Activation, da_act, du_act, true),
                (Branch::Deactivation, da_deact, du_deact, false),
                (Branch::Auto, da_deact, du_deact, false),
            ] {
                let r = m.residual_jacobian(&k, &y, &u, td, br);
                let g = inv_tau(&m.units[i], a, activating);
                assert!(
                    close(r.f_y[(ai, ai)], da) && close(r.f_y[(ai, ai)], g),
                    "{br:?}: ∂F_a/∂a = {} vs one-sided FD {da} and 1/τ = {g} (a = u = {a})",
                    r.f_y[(ai, ai)]
                );
                assert!(
                    close(r.f_u[(ai, i)], du) && close(r.f_u[(ai, i)], -g),
                    "{br:?}: ∂F_a/∂u = {} vs one-sided FD {du} and −1/τ = {} (a = u = {a})",
                    r.f_u[(ai, i)],
                    -g
                );
            }
            // The two branches really differ here (τ_a(0.5 + 1.5a) ≠ τ_d/(0.5 + 1.5a)).
            assert!(!close(da_act, da_deact));
        }
    }
}

/// `derivatives`, checked: each fibre velocity it returns must zero that unit's balance residual
/// (|R| ≤ 1e-12; R is a force over f_m0). Panics where it does not.
fn checked_derivatives<const M: usize, const N: usize>(
    m: &Model<M, N>,
    y: &SVector<f64, N>,
    u: &SVector<f64, M>,
) -> Option<SVector<f64, N>> {
    let k = m.derivatives(y, u, 0.0).unwrap();
    for i in 0..M {
        let e = m.units[i].eval(y[THETA], y[fiber::<M>(i)], k[fiber::<M>(i)], y[act::<M>(i)]);
        assert!(
            e.residual.abs() <= 1e-12,
            "derivatives: l̇_m[{i}] = {} leaves R = {:e} at y = {:?}",
            k[fiber::<M>(i)],
            e.residual,
            y.as_slice()
        );
    }
    Some(k)
}

/// Differences of a map along one direction with step h (in units of `scale`): central, and
/// second-order one-sided on the + and − side, plus the values at ±h (to read the side's l̇_m).
struct Sides<const R: usize> {
    central: SVector<f64, R>,
    plus: SVector<f64, R>,
    minus: SVector<f64, R>,
    at_plus: SVector<f64, R>,
    at_minus: SVector<f64, R>,
}

fn sides<const R: usize>(h: f64, scale: f64, f: impl Fn(f64) -> SVector<f64, R>) -> Sides<R> {
    let g = |s: f64| f(s * scale);
    Sides {
        central: (g(h) - g(-h)) / (2.0 * h * scale),
        plus: one_sided(h, 1.0, g) / scale,
        minus: one_sided(h, -1.0, g) / scale,
        at_plus: f(h * scale),
        at_minus: f(-h * scale),
    }
}

/// `linearize` at an equilibrium against one-sided differences of `derivatives`.
///
/// Two kinds of row have a kink at the equilibrium:
/// - the activation rows (u = a): `Branch::Activation` is the side u > a (a perturbed down, u
///   up), `Branch::Deactivation` the side u < a;
/// - the fibre rows (l̇_m = 0, eq. 4.12's kink): `linearize` evaluates F_K at the fibre velocity
///   that `derivatives` returns at the equilibrium, and eq. 4.12 is on its shortening branch for
///   l̇_m ≤ 0. At an equilibrium that velocity is round-off (|l̇_m| ~ 1e-16 m/s), so each fibre
///   row is compared with the difference taken on the side whose perturbed l̇_m has that sign
///   (l̇_m ≤ 0: shortening; > 0: lengthening).
///
/// The θ and θ̈ rows are smooth there (tendon on its toe, no passive force): central differences.
fn check_linearize_at_equilibrium<const M: usize, const N: usize>(
    name: &str,
    m: &Model<M, N>,
    y: SVector<f64, N>,
    u: SVector<f64, M>,
) where
    Model<M, N>: ModelSize<M, N>,
{
    let (sy, _, su) = scales(m);
    // The equilibrium is a rest point: ẏ = 0 up to the equilibrium solver's tolerance.
    let k0 = checked_derivatives(m, &y, &u).unwrap();
    for i in 0..N {
        let tol = if i == OMEGA { 1e-10 } else { 1e-12 };
        assert!(
            k0[i].abs() < tol,
            "{name}: ẏ[{i}] = {} at the equilibrium",
            k0[i]
        );
    }
    // The equilibrium lies on smooth pieces of every curve except at l̇_m = 0 and u = a.
    let mut cov = Coverage::default();
    for i in 0..M {
        assert!(away_from_kinks(
            &m.units[i],
            y[THETA],
            y[fiber::<M>(i)],
            0.0,
            y[act::<M>(i)],
            u[i],
            false,
            false,
            &mut cov
        ));
    }
    let h = H_DERIVATIVES;
    let cols_y: Vec<Sides<N>> = (0..N)
        .map(|j| {
            sides(h, sy[j], |s| {
                let mut yy = y;
                yy[j] += s;
                checked_derivatives(m, &yy, &u).expect("wrong fibre velocity")
            })
        })
        .collect();
    let cols_u: Vec<Sides<N>> = (0..M)
        .map(|j| {
            sides(h, su[j], |s| {
                let mut uu = u;
                uu[j] += s;
                checked_derivatives(m, &y, &uu).expect("wrong fibre velocity")
            })
        })
        .collect();
    let mut fibre_sides = [0usize; 2];
    for branch in [Branch::Activation, Branch::Deactivation] {
        // Entry (row, column) of the difference on the side that matches the code's branches.
        let pick = |d: &Sides<N>, row: usize, is_u: bool| -> (f64, Option<bool>) {
            if (0..M).any(|i| act::<M>(i) == row) {
                // u > a: the + side of u, the − side of a.
                let plus = (branch == Branch::Activation) == is_u;
                (if plus { d.plus[row] } else { d.minus[row] }, None)
            } else if (0..M).any(|i| fiber::<M>(i) == row) {
                let sign = if k0[row] <= 0.0 { -1.0 } else { 1.0 };
                if d.at_plus[row] * sign >= 0.0 {
                    (d.plus[row], Some(true))
                } else {
                    assert!(
                        d.at_minus[row] * sign >= 0.0,
                        "{name}: no side with sign {sign}"
                    );
                    (d.minus[row], Some(false))
                }
            } else {
                (d.central[row], None)
            }
        };
        let mut fd_a = SMatrix::<f64, N, N>::zeros();
        let mut fd_b = SMatrix::<f64, N, M>::zeros();
        for row in 0..N {
            for j in 0..N {
                let (v, side) = pick(&cols_y[j], row, false);
                fd_a[(row, j)] = v;
                if let Some(plus) = side {
                    fibre_sides[plus as usize] += 1;
                }
            }
            for j in 0..M {
                fd_b[(row, j)] = pick(&cols_u[j], row, true).0;
            }
        }
        let lin = m.linearize(&y, &u, branch).unwrap();
        let rows = row_reference((&lin.a, &sy), (&lin.b, &su), (&lin.b, &su));
        for (block, (ratio, i, j)) in [
            ("A", worst_ratio(&lin.a, &fd_a, &sy, &rows)),
            ("B", worst_ratio(&lin.b, &fd_b, &su, &rows)),
        ] {
            let (an, fd) = if block == "A" {
                (lin.a[(i, j)], fd_a[(i, j)])
            } else {
                (lin.b[(i, j)], fd_b[(i, j)])
            };
            assert!(
                ratio <= 1.0,
                "{name}, {branch:?}: {block}[({i}, {j})] = {an:e} vs finite difference {fd:e}"
            );
        }
        // Activation rows, analytically: ∂ȧ/∂a = −1/τ and ∂ȧ/∂u = 1/τ on the chosen branch.
        for i in 0..M {
            let ai = act::<M>(i);
            let g = inv_tau(&m.units[i], y[ai], branch == Branch::Activation);
            assert!(
                (lin.a[(ai, ai)] + g).abs() <= 1e-12 * g,
                "{name}: ∂ȧ/∂a ≠ −1/τ"
            );
            assert!(
                (lin.b[(ai, i)] - g).abs() <= 1e-12 * g,
                "{name}: ∂ȧ/∂u ≠ 1/τ"
            );
        }
    }
    // Both sides were needed: the fibre rows' columns move l̇_m both ways.
    assert!(fibre_sides[0] > 0 && fibre_sides[1] > 0, "{fibre_sides:?}");
}

#[test]
fn sol_linearization_at_equilibrium_matches_finite_differences() {
    let m = ModelConfig::new(Variant::Sol).build_single().unwrap();
    let e = m.equilibrium(0.2).unwrap();
    check_linearize_at_equilibrium("SOL", &m, e.state, e.excitation);
}

#[test]
fn pair_linearization_at_equilibrium_matches_finite_differences() {
    let m = ModelConfig::new(Variant::MgSol).build_pair().unwrap();
    let e = m.equilibrium(0.12).unwrap();
    check_linearize_at_equilibrium("MG+SOL", &m, e.state, e.excitation);
}

/// Fourth-order central difference (Richardson of the steps h and 2h) of `f` along each e_j,
/// with step `h × scale_j`, or `None` if any evaluation is `None`.
fn central4_checked<const R: usize, const C: usize>(
    scale: &SVector<f64, C>,
    h: f64,
    f: impl Fn(usize, f64) -> Option<SVector<f64, R>>,
) -> Option<SMatrix<f64, R, C>> {
    let mut d = SMatrix::<f64, R, C>::zeros();
    for j in 0..C {
        let hj = h * scale[j];
        let d1 = f(j, hj)? - f(j, -hj)?;
        let d2 = f(j, 2.0 * hj)? - f(j, -2.0 * hj)?;
        d.set_column(j, &((d1 * 8.0 - d2) / (12.0 * hj)));
    }
    Some(d)
}

/// Away from equilibria and kinks, `linearize` against central differences of `derivatives`.
///
/// `derivatives` stops its fibre-velocity solve at |R| < 1e-14, which puts noise of up to
/// 1e-14/|∂R/∂l̇_m| on l̇_m; a fourth-order difference with a larger step (1e-4 of each scale,
/// Richardson of h and 2h) keeps both that noise and the truncation error far below RTOL. The
/// points whose differences would move any l̇_m across 0 are skipped too.
fn check_linearize_random<const M: usize, const N: usize>(
    name: &str,
    m: &Model<M, N>,
    seed: u64,
    samples: usize,
) where
    Model<M, N>: ModelSize<M, N>,
{
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (sy, _, su) = scales(m);
    let (mut done, mut skipped) = (0, 0);
    let mut cov = Coverage::default();
    let mut worst: f64 = 0.0;
    while done < samples {
        let (_, y, u, _) = sample_point(m, &mut rng, &mut Coverage::default());
        let Some(k) = checked_derivatives(m, &y, &u) else {
            skipped += 1;
            continue;
        };
        // Keep the point only if the fibre velocities it implies are away from l̇_m = 0 too.
        let mut trial = cov;
        let ok = (0..M).all(|i| {
            away_from_kinks(
                &m.units[i],
                y[THETA],
                y[fiber::<M>(i)],
                k[fiber::<M>(i)],
                y[act::<M>(i)],
                u[i],
                true,
                true,
                &mut trial,
            )
        });
        if !ok {
            continue;
        }
        let same_side = |kk: SVector<f64, N>| {
            (0..M)
                .all(|i| kk[fiber::<M>(i)] * k[fiber::<M>(i)] > 0.0)
                .then_some(kk)
        };
        let fd_a = central4_checked(&sy, H_RANDOM_LINEARIZE, |j, h| {
            let mut yy = y;
            yy[j] += h;
            checked_derivatives(m, &yy, &u).and_then(same_side)
        });
        let fd_b = central4_checked(&su, H_RANDOM_LINEARIZE, |j, h| {
            let mut uu = u;
            uu[j] += h;
            checked_derivatives(m, &y, &uu).and_then(same_side)
        });
        let (Some(fd_a), Some(fd_b)) = (fd_a, fd_b) else {
            skipped += 1;
            continue;
        };
        cov = trial;
        done += 1;
        let lin = m.linearize(&y, &u, Branch::Auto).unwrap();
        let rows = row_reference((&lin.a, &sy), (&lin.b, &su), (&lin.b, &su));
        let (ra, ia, ja) = worst_ratio(&lin.a, &fd_a, &sy, &rows);
        let (rb, ib, jb) = worst_ratio(&lin.b, &fd_b, &su, &rows);
        assert!(
            ra <= 1.0,
            "{name}: A[({ia}, {ja})] = {:e} vs FD {:e} at y = {:?}, u = {:?}",
            lin.a[(ia, ja)],
            fd_a[(ia, ja)],
            y.as_slice(),
            u.as_slice()
        );
        assert!(
            rb <= 1.0,
            "{name}: B[({ib}, {jb})] = {:e} vs FD {:e} at y = {:?}, u = {:?}",
            lin.b[(ib, jb)],
            fd_b[(ib, jb)],
            y.as_slice(),
            u.as_slice()
        );
        worst = worst.max(ra).max(rb);
    }
    eprintln!(
        "{name}: linearize at {samples} random states, worst error/tolerance = {worst:.3e}, \
         {skipped} points skipped where a difference crossed l̇_m = 0"
    );
    cov.assert_all_pieces(name);
}

#[test]
fn sol_linearization_at_random_states_matches_central_differences() {
    let m = ModelConfig::new(Variant::Sol).build_single().unwrap();
    check_linearize_random("SOL", &m, 6, 300);
}

#[test]
fn pair_linearization_at_random_states_matches_central_differences() {
    let m = ModelConfig::new(Variant::MgSol).build_pair().unwrap();
    check_linearize_random("MG+SOL", &m, 7, 300);
}

/// A (θ, l_m, a) drawn over the box, one in ten at a = 0.
fn draw_fiber_state(rng: &mut ChaCha8Rng, unit: &MuscleTendonUnit, n: usize) -> (f64, f64, f64) {
    let theta = rng.random_range(-0.2..0.4);
    let lm = rng.random_range(0.4..1.8) * unit.p.lm0;
    let a = if n.is_multiple_of(10) {
        0.0
    } else {
        rng.random_range(0.0..1.0)
    };
    (theta, lm, a)
}

const FIBER_CASES: [(Variant, Option<f64>, u64); 4] = [
    (Variant::Sol, None, 8),
    (Variant::Mg, None, 9),
    (Variant::Sol, Some(0.0), 10),
    (Variant::Mg, Some(0.0), 11),
];

fn unit_model(variant: Variant, damping: Option<f64>) -> Model<1, 4> {
    let mut c = ModelConfig::new(variant);
    if let Some(b) = damping {
        c.set("fiber_damping", b).unwrap();
    }
    c.build_single().unwrap()
}

/// `fiber_velocity` returns `Some` exactly where the balance R(l̇_m) = 0 has a root: R is
/// non-increasing in l̇_m, so a root exists in [−V, V] iff R(−V) ≥ 0 ≥ R(V). With V = 10^6 l̇_max
/// (far beyond any physical velocity) a `None` must have R(−V) and R(V) of one sign, and a `Some`
/// needs fibre damping or a·f_l > 0 or R ≡ 0. With damping there is always a root.
#[test]
fn fiber_velocity_is_none_only_without_a_root() {
    for (variant, damping, seed) in FIBER_CASES {
        let m = unit_model(variant, damping);
        let unit = &m.units[0];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut some, mut none) = (0, 0);
        for n in 0..4000 {
            let (theta, lm, a) = draw_fiber_state(&mut rng, unit, n);
            let r = |v: f64| unit.eval(theta, lm, v, a).residual;
            let wide = 1e6 * unit.vmax_abs;
            let (lo, hi) = (r(-wide), r(wide));
            match unit.fiber_velocity(theta, lm, a) {
                Some(v) => {
                    some += 1;
                    assert!(v.is_finite() && v.abs() < wide);
                    assert!(lo >= 0.0 && hi <= 0.0, "Some({v}) but R(±V) = {lo}, {hi}");
                }
                None => {
                    none += 1;
                    assert_eq!(damping, Some(0.0), "None with fibre damping > 0");
                    assert!(
                        lo * hi > 0.0,
                        "None at θ = {theta}, l_m = {lm}, a = {a}, but R(±V) = {lo}, {hi}"
                    );
                }
            }
        }
        assert!(
            some > 1000,
            "{variant:?} β = {damping:?}: only {some} roots"
        );
        if damping.is_some() {
            // Without damping the balance has no root where the tendon pulls harder than the
            // fibre can (a = 0, say, with no passive force): both outcomes must be exercised.
            assert!(
                none > 0,
                "{variant:?} β = 0: no state without a root was drawn"
            );
        }
    }
}

/// `fiber_velocity`'s root zeroes the balance residual R(l̇_m), over the whole box and with and
/// without fibre damping.
///
/// Regression: the safeguarded Newton once returned its bracket midpoint instead of the root it
/// had converged to (|R| up to 0.1 in about 7 % of the box).
#[test]
fn fiber_velocity_zeroes_the_balance_residual() {
    for (variant, damping, seed) in FIBER_CASES {
        let m = unit_model(variant, damping);
        let unit = &m.units[0];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for n in 0..4000 {
            let (theta, lm, a) = draw_fiber_state(&mut rng, unit, n);
            let r = |v: f64| unit.eval(theta, lm, v, a).residual;
            let Some(v) = unit.fiber_velocity(theta, lm, a) else {
                continue;
            };
            // R is a force over f_m0: the root must zero it to round-off.
            let scale = 1.0 + unit.eval(theta, lm, v, a).tendon_force / unit.p.fm0;
            assert!(
                r(v).abs() <= 1e-12 * scale,
                "{variant:?} β = {damping:?}: R({v}) = {:e} at θ = {theta}, l_m = {lm}, a = {a}",
                r(v)
            );
        }
    }
}
