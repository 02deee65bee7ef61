//! Active force-length relationship f_l(l̃), with l̃ = l_m / l_m0 (chapter 3).
//!
//! The seven curves of chapter 3 (eqs. 3.2-3.7 and the natural cubic spline of §3.2.5) and
//! Thelen's (2003) Gaussian, which is not chapter 3's but OpenSim's. Each is written once here, in
//! the thesis's own parameters ([`ForceLength::from_params`], used by the least-squares fits of
//! `swaygym.force_length`), and each default curve is the thesis's fit to its simulated data
//! (§A.2) normalised by its own optimum, f̄(l̃) = f(l_m l̃)/f_m (§3.3), so that f_l(1) = 1 at the
//! maximum and the curves are interchangeable in the muscle. The f_m, l_m used are those of the
//! fitted curve itself, found by [`ForceLength::optimum`] (for the asymmetric Gaussian the thesis's
//! rounded f_m = 2.300, l_m = 2.052 are kept, so its f_l(1) = 0.9987; the curve SwayGym has always
//! used). Every curve is clipped at zero.
//!
//! Smoothness and the slope at a kink. The asymmetric Gaussian, Otten, Kaufman (for a fixed
//! index of architecture i_a), the polynomial and Thelen are C^∞ where positive. The GHJ diagram
//! is C⁰ at its five knots; the natural cubic spline is C² at its three inner knots and C⁰ at the
//! two end knots, where it meets the zero outside; the joined Bézier curve is C¹ at its four joins
//! (joined quadratics that share tangent lines: the thesis calls it C², but the curvature jumps)
//! and C⁰ at its two end points. Where a curve is not differentiable, [`ForceLength::eval`] returns
//! the slope of the piece to the right, the one that starts at that length (`l ≥ l_k`): at a
//! curve's first knot the slope of the rising piece, at its last knot 0. Where a clipped smooth
//! curve (asymmetric Gaussian, polynomial) meets zero, the slope is 0. The implicit integrator's
//! Newton iteration and the linearisation therefore see a one-sided Jacobian there, exact on
//! either side of the knot: tests/force_length.rs checks the slopes and the convention,
//! tests/test_force_length_env.py the integrator stepping across a GHJ knot and the
//! linearisation on one.

use crate::lanes::{if_else, F64x4, Real, LANES};

/// A normalised active force-length curve: value and slope d f_l / d l̃.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceLength {
    /// eq. 3.7: f = −c0 + c1 exp(−((l̃ − c2)/(c3 + c4 l̃))²), clipped at 0.
    AsymmetricGaussian { c: [f64; 5] },
    /// Thelen (2003): f = exp(−(l̃ − 1)²/γ).
    ThelenGaussian { gamma: f64 },
    /// eq. 3.2: piecewise linear through five knots (l̃_k, f_k), zero outside.
    Ghj { knots: [(f64, f64); 5] },
    /// eq. 3.3 (Otten 1987): f = f_m exp(−|((l/l_m)^β − 1)/ω|^ρ). The thesis prints (ε+1)β; the
    /// power is Otten's and the only reading that peaks at l_m. |·| keeps a non-integer ρ real.
    Otten {
        fm: f64,
        lm: f64,
        beta: f64,
        omega: f64,
        rho: f64,
    },
    /// eq. 3.4 (Kaufman et al. 1989): for i_a < 1, f = f_m exp(−(((l/l_m)^β − 1)/ω)²) with
    /// β = a_k(1 − 1/i_a), ω = b_k(1 − i_a); for i_a ≥ 1, f = f_m exp(−(c_k ln(l/l_m))²).
    Kaufman {
        fm: f64,
        lm: f64,
        ia: f64,
        ak: f64,
        bk: f64,
        ck: f64,
    },
    /// eq. 3.5: f = b4 l⁴ + b3 l³ + b2 l² + b1 l + b0 on [lo, hi], the edges of its hump: a root,
    /// or a local minimum where the quartic turns up again before reaching zero (§A.2.0.5's does
    /// at 3.5 µm, f = 0.35 × 10⁻⁷ N). Beyond an edge the curve keeps the edge's value, so a muscle
    /// never sees the quartic's rise; clipped at 0.
    Polynomial { b: [f64; 5], lo: f64, hi: f64 },
    /// §3.2.5: natural cubic spline through the five GHJ knots, with second derivatives `m` at the
    /// knots (m_1 = m_5 = 0); zero outside [l_1, l_5].
    CubicSpline { knots: [(f64, f64); 5], m: [f64; 5] },
    /// eq. 3.6: five joined Bézier curves (linear, three quadratics, linear) on the nine control
    /// points (the GHJ knots and their midpoints); zero outside [l_1, l_5].
    Bezier { p: [(f64, f64); 9] },
}

/// Curve names, in the order of chapter 3 (eqs. 3.2-3.7, then Thelen).
pub const NAMES: [&str; 8] = [
    "ghj",
    "otten",
    "kaufman",
    "polynomial",
    "cubic_spline",
    "bezier",
    "asymmetric_gaussian",
    "thelen",
];

/// §A.2.0.4 sarcomere fit, normalised: f_m = 2.300 (×10⁻⁷ N), l_m = 2.052 (µm).
const AG_FM: f64 = 2.300;
const AG_LM: f64 = 2.052;
/// §A.2.0.4: c_0..c_4 (c_0, c_1 in 10⁻⁷ N; c_2, c_3 in µm; c_4 dimensionless).
pub const AG_C: [f64; 5] = [0.144, 2.437, 2.041, 0.474, 0.200];

/// §A.2.0.1 GHJ fit: d_1..d_5 (µm), f_a, f_b (10⁻⁷ N).
pub const GHJ_PARAMS: [f64; 7] = [1.157, 0.525, 0.266, 0.276, 1.420, 1.949, 0.296];
/// §A.2.0.2 cubic-spline fit: d_1..d_5 (µm), f_a, f_b (10⁻⁷ N).
pub const SPLINE_PARAMS: [f64; 7] = [0.997, 0.262, 0.171, 1.442, 0.928, 0.584, 0.644];
/// §A.2.0.3 Bézier fit: d_1..d_5 (µm), f_a, f_b (10⁻⁷ N).
pub const BEZIER_PARAMS: [f64; 7] = [1.108, 0.510, 0.400, 0.247, 1.308, 1.927, 0.339];
/// §A.2.0.5 polynomial fit: b_4, b_3, b_2, b_1, b_0 (10⁻⁷ N µm⁻ᵏ).
pub const POLY_PARAMS: [f64; 5] = [0.345, -2.617, 5.308, -0.405, -2.824];
/// §A.2.0.6 Kaufman fit: f_m (10⁻⁷ N), l_m (µm), i_a, a_k, b_k, c_k (dimensionless).
pub const KAUFMAN_PARAMS: [f64; 6] = [2.36, 1.98, 0.77, 1.98, 0.99, 0.1];
/// §A.2.0.7 Otten fit: f_m (10⁻⁷ N), l_m (µm), β, ω, ρ (dimensionless).
pub const OTTEN_PARAMS: [f64; 5] = [2.24, 2.01, 0.269, 0.12, 2.0];
/// Thelen (2003): shape factor γ (dimensionless).
const THELEN_GAMMA: f64 = 0.45;

impl Default for ForceLength {
    fn default() -> Self {
        Self::asymmetric_gaussian()
    }
}

/// Knots (l_k, f_k) of eq. 3.2 from (d_1..d_5, f_a, f_b): l_1 = d_1, l_{k+1} = l_k + d_{k+1};
/// f_1 = f_5 = 0, f_2 = f_a, f_3 = f_4 = f_a + f_b.
fn ghj_knots(p: &[f64]) -> [(f64, f64); 5] {
    let f = [0.0, p[5], p[5] + p[6], p[5] + p[6], 0.0];
    let mut knots = [(0.0, 0.0); 5];
    let mut acc = 0.0;
    for k in 0..5 {
        acc += p[k];
        knots[k] = (acc, f[k]);
    }
    knots
}

/// Second derivatives of the natural cubic spline through `knots` (Press 2007, §3.3).
fn natural_spline(knots: &[(f64, f64); 5]) -> [f64; 5] {
    // Tridiagonal system for m_2..m_4 (m_1 = m_5 = 0), solved by the Thomas algorithm.
    let h: Vec<f64> = (0..4).map(|k| knots[k + 1].0 - knots[k].0).collect();
    let mut diag = [0.0; 3];
    let mut rhs = [0.0; 3];
    for i in 0..3 {
        let k = i + 1;
        diag[i] = 2.0 * (h[k - 1] + h[k]);
        rhs[i] =
            6.0 * ((knots[k + 1].1 - knots[k].1) / h[k] - (knots[k].1 - knots[k - 1].1) / h[k - 1]);
    }
    let sub = [0.0, h[1], h[2]];
    let sup = [h[1], h[2], 0.0];
    for i in 1..3 {
        let w = sub[i] / diag[i - 1];
        diag[i] -= w * sup[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    let mut x = [0.0; 3];
    x[2] = rhs[2] / diag[2];
    for i in (0..2).rev() {
        x[i] = (rhs[i] - sup[i] * x[i + 1]) / diag[i];
    }
    [0.0, x[0], x[1], x[2], 0.0]
}

/// The nine control points of eq. 3.6: the knots at odd places, their midpoints between.
fn bezier_points(knots: &[(f64, f64); 5]) -> [(f64, f64); 9] {
    let mut p = [(0.0, 0.0); 9];
    for k in 0..5 {
        p[2 * k] = knots[k];
    }
    for k in 0..4 {
        p[2 * k + 1] = (
            0.5 * (knots[k].0 + knots[k + 1].0),
            0.5 * (knots[k].1 + knots[k + 1].1),
        );
    }
    p
}

fn poly(b: &[f64; 5], l: f64) -> (f64, f64) {
    let f = (((b[0] * l + b[1]) * l + b[2]) * l + b[3]) * l + b[4];
    let df = ((4.0 * b[0] * l + 3.0 * b[1]) * l + 2.0 * b[2]) * l + b[3];
    (f, df)
}

/// The hump of a quartic: its local maximum with the largest positive value, and on each side
/// the nearest root or, if the quartic turns up again before reaching zero, its local minimum
/// (where the slope is zero). Critical points are bracketed on a fine grid inside the Cauchy bound.
fn poly_hump(b: &[f64; 5]) -> Option<(f64, f64, f64)> {
    let lead = b.iter().position(|v| *v != 0.0)?;
    let bound = 1.0
        + b[lead + 1..]
            .iter()
            .map(|v| (v / b[lead]).abs())
            .fold(0.0, f64::max);
    let n = 20_000;
    let step = 2.0 * bound / n as f64;
    let mut best: Option<(f64, f64)> = None;
    for i in 0..n {
        let (l0, l1) = (-bound + step * i as f64, -bound + step * (i + 1) as f64);
        if poly(b, l0).1 > 0.0 && poly(b, l1).1 <= 0.0 {
            let lm = bisect(|l| poly(b, l).1 > 0.0, l0, l1);
            let f = poly(b, lm).0;
            if f > 0.0 && best.is_none_or(|(_, fb)| f > fb) {
                best = Some((lm, f));
            }
        }
    }
    let (lm, _) = best?;
    // Walk out from the hump until f ≤ 0 or f turns up, then bisect on that condition.
    let edge = |dir: f64| {
        let stop = |l: f64| poly(b, l).0 <= 0.0 || poly(b, l).1 * dir >= 0.0;
        let mut l = lm + dir * step;
        while !stop(l) && (l - lm).abs() < 2.0 * bound {
            l += dir * step;
        }
        bisect(|x| !stop(x), l - dir * step, l)
    };
    Some((edge(-1.0), lm, edge(1.0)))
}

/// The end of [a, b] where `inside` stops holding (`inside(a)` true, `inside(b)` false).
fn bisect(inside: impl Fn(f64) -> bool, mut a: f64, mut b: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (a + b);
        if inside(mid) {
            a = mid;
        } else {
            b = mid;
        }
    }
    b
}

/// Error from [`ForceLength::from_params`] or [`ForceLength::by_name`]: names the bad value.
pub fn unknown_name(name: &str) -> String {
    let valid: Vec<String> = NAMES.iter().map(|n| format!("{n:?}")).collect();
    format!("force_length = {name:?} is not one of {}", valid.join(", "))
}

impl ForceLength {
    /// eq. 3.7 with §A.2.0.4's coefficients in units of l / l_m0 and f / f_m0.
    pub fn asymmetric_gaussian() -> Self {
        ForceLength::AsymmetricGaussian {
            c: [
                AG_C[0] / AG_FM,
                AG_C[1] / AG_FM,
                AG_C[2] / AG_LM,
                AG_C[3] / AG_LM,
                AG_C[4],
            ],
        }
    }

    /// Thelen (2003) Gaussian with shape factor γ = 0.45.
    pub fn thelen() -> Self {
        ForceLength::ThelenGaussian {
            gamma: THELEN_GAMMA,
        }
    }

    /// GHJ diagram (eq. 3.2) of §A.2.0.1, normalised: lengths by the plateau's centre
    /// (l_3 + l_4)/2 = 2.086 µm, forces by the plateau force f_a + f_b = 2.245.
    pub fn ghj() -> Self {
        let raw = Self::from_params("ghj", &GHJ_PARAMS).expect("§A.2.0.1");
        let ForceLength::Ghj { knots } = raw else {
            unreachable!()
        };
        raw.scaled(0.5 * (knots[2].0 + knots[3].0), knots[2].1)
    }

    /// The curve of `name` in the thesis's own parameters and units (not normalised):
    ///
    /// | name | parameters | eq. |
    /// |---|---|---|
    /// | `ghj`, `cubic_spline`, `bezier` | d_1..d_5, f_a, f_b | 3.2, §3.2.5, 3.6 |
    /// | `otten` | f_m, l_m, β, ω, ρ | 3.3 |
    /// | `kaufman` | f_m, l_m, i_a, a_k, b_k, c_k | 3.4 |
    /// | `polynomial` | b_4, b_3, b_2, b_1, b_0 | 3.5 |
    /// | `asymmetric_gaussian` | c_0..c_4 | 3.7 |
    /// | `thelen` | γ | Thelen (2003) |
    pub fn from_params(name: &str, p: &[f64]) -> Result<Self, String> {
        let want = match name {
            "ghj" | "cubic_spline" | "bezier" => 7,
            "otten" => 5,
            "kaufman" => 6,
            "polynomial" => 5,
            "asymmetric_gaussian" => 5,
            "thelen" => 1,
            _ => return Err(unknown_name(name)),
        };
        if p.len() != want {
            return Err(format!(
                "force_length {name:?} takes {want} parameters, got {}",
                p.len()
            ));
        }
        if let Some(v) = p.iter().find(|v| !v.is_finite()) {
            return Err(format!(
                "force_length {name:?}: parameter {v} is not finite"
            ));
        }
        if want == 7 {
            if let Some(d) = p[..5].iter().find(|d| **d <= 0.0) {
                return Err(format!(
                    "force_length {name:?}: the knot spacings d_1..d_5 must be positive, got {d}"
                ));
            }
        }
        Ok(match name {
            "ghj" => ForceLength::Ghj {
                knots: ghj_knots(p),
            },
            "cubic_spline" => {
                let knots = ghj_knots(p);
                ForceLength::CubicSpline {
                    knots,
                    m: natural_spline(&knots),
                }
            }
            "bezier" => ForceLength::Bezier {
                p: bezier_points(&ghj_knots(p)),
            },
            "otten" => ForceLength::Otten {
                fm: p[0],
                lm: p[1],
                beta: p[2],
                omega: p[3],
                rho: p[4],
            },
            "kaufman" => ForceLength::Kaufman {
                fm: p[0],
                lm: p[1],
                ia: p[2],
                ak: p[3],
                bk: p[4],
                ck: p[5],
            },
            "polynomial" => {
                let b = [p[0], p[1], p[2], p[3], p[4]];
                let (lo, _, hi) = poly_hump(&b)
                    .ok_or_else(|| format!("polynomial {b:?} has no positive hump"))?;
                ForceLength::Polynomial { b, lo, hi }
            }
            "asymmetric_gaussian" => ForceLength::AsymmetricGaussian {
                c: [p[0], p[1], p[2], p[3], p[4]],
            },
            _ => ForceLength::ThelenGaussian { gamma: p[0] },
        })
    }

    /// The thesis's fit to its simulated data (§A.2), in its own units (µm, 10⁻⁷ N).
    pub fn thesis_params(name: &str) -> Option<&'static [f64]> {
        Some(match name {
            "ghj" => &GHJ_PARAMS,
            "cubic_spline" => &SPLINE_PARAMS,
            "bezier" => &BEZIER_PARAMS,
            "otten" => &OTTEN_PARAMS,
            "kaufman" => &KAUFMAN_PARAMS,
            "polynomial" => &POLY_PARAMS,
            "asymmetric_gaussian" => &AG_C,
            "thelen" => std::slice::from_ref(&THELEN_GAMMA),
            _ => return None,
        })
    }

    /// The normalised curve by name (see [`NAMES`]): the §A.2 fit divided by its optimum.
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "asymmetric_gaussian" => Some(Self::asymmetric_gaussian()),
            "thelen" => Some(Self::thelen()),
            "ghj" => Some(Self::ghj()),
            _ => {
                let raw = Self::from_params(name, Self::thesis_params(name)?).ok()?;
                let (lm, fm) = raw.optimum();
                Some(raw.scaled(lm, fm))
            }
        }
    }

    /// [`ForceLength::by_name`], or an error naming the value and listing the valid ones.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::by_name(name).ok_or_else(|| unknown_name(name))
    }

    pub fn name(&self) -> &'static str {
        match self {
            ForceLength::AsymmetricGaussian { .. } => "asymmetric_gaussian",
            ForceLength::ThelenGaussian { .. } => "thelen",
            ForceLength::Ghj { .. } => "ghj",
            ForceLength::Otten { .. } => "otten",
            ForceLength::Kaufman { .. } => "kaufman",
            ForceLength::Polynomial { .. } => "polynomial",
            ForceLength::CubicSpline { .. } => "cubic_spline",
            ForceLength::Bezier { .. } => "bezier",
        }
    }

    /// The same curve in scaled units: g(l̃) = f(l_m l̃) / f_m.
    pub fn scaled(&self, lm: f64, fm: f64) -> Self {
        let sk = |k: &(f64, f64)| (k.0 / lm, k.1 / fm);
        match *self {
            ForceLength::AsymmetricGaussian { c } => ForceLength::AsymmetricGaussian {
                c: [c[0] / fm, c[1] / fm, c[2] / lm, c[3] / lm, c[4]],
            },
            ForceLength::ThelenGaussian { .. } => *self,
            ForceLength::Ghj { knots } => ForceLength::Ghj {
                knots: knots.map(|k| sk(&k)),
            },
            ForceLength::Otten {
                fm: f0,
                lm: l0,
                beta,
                omega,
                rho,
            } => ForceLength::Otten {
                fm: f0 / fm,
                lm: l0 / lm,
                beta,
                omega,
                rho,
            },
            ForceLength::Kaufman {
                fm: f0,
                lm: l0,
                ia,
                ak,
                bk,
                ck,
            } => ForceLength::Kaufman {
                fm: f0 / fm,
                lm: l0 / lm,
                ia,
                ak,
                bk,
                ck,
            },
            ForceLength::Polynomial { b, lo, hi } => ForceLength::Polynomial {
                b: [
                    b[0] * lm.powi(4) / fm,
                    b[1] * lm.powi(3) / fm,
                    b[2] * lm.powi(2) / fm,
                    b[3] * lm / fm,
                    b[4] / fm,
                ],
                lo: lo / lm,
                hi: hi / lm,
            },
            ForceLength::CubicSpline { knots, m } => ForceLength::CubicSpline {
                knots: knots.map(|k| sk(&k)),
                m: m.map(|v| v * lm * lm / fm),
            },
            ForceLength::Bezier { p } => ForceLength::Bezier {
                p: p.map(|k| sk(&k)),
            },
        }
    }

    /// Lengths outside which the curve is zero (or negligible), for the optimum's search.
    fn support(&self) -> (f64, f64) {
        match *self {
            ForceLength::Ghj { knots } | ForceLength::CubicSpline { knots, .. } => {
                (knots[0].0, knots[4].0)
            }
            ForceLength::Bezier { p } => (p[0].0, p[8].0),
            ForceLength::Polynomial { lo, hi, .. } => (lo, hi),
            ForceLength::AsymmetricGaussian { c } => (
                c[2] - 4.0 * c[3].abs(),
                c[2] + 4.0 * (c[3].abs() + c[4].abs() * c[2]) + 1.0,
            ),
            ForceLength::Otten { lm, .. } | ForceLength::Kaufman { lm, .. } => (0.0, 3.0 * lm),
            ForceLength::ThelenGaussian { .. } => (0.0, 3.0),
        }
    }

    /// (l_m, f_m): the length of the curve's maximum and its value, by a 4001-point scan of the
    /// support refined by golden-section search (l_m to ~1e-8, √ε on a flat top); exact for
    /// Otten, Kaufman and Thelen (l_m, f_m are parameters) and the GHJ plateau (its centre).
    pub fn optimum(&self) -> (f64, f64) {
        match *self {
            ForceLength::Otten { fm, lm, .. } | ForceLength::Kaufman { fm, lm, .. } => {
                return (lm, fm)
            }
            ForceLength::ThelenGaussian { .. } => return (1.0, 1.0),
            // A plateau (f_3 = f_4): its centre, the l_m of Table 3.1 and of `ghj()`.
            ForceLength::Ghj { knots } if knots[2].1 == knots[3].1 => {
                return (0.5 * (knots[2].0 + knots[3].0), knots[2].1)
            }
            _ => {}
        }
        let (lo, hi) = self.support();
        let n = 4000;
        let f = |l: f64| self.eval(l).0;
        let (mut best, mut fbest) = (lo, f(lo));
        for i in 1..=n {
            let l = lo + (hi - lo) * i as f64 / n as f64;
            if f(l) > fbest {
                (best, fbest) = (l, f(l));
            }
        }
        let step = (hi - lo) / n as f64;
        let (mut a, mut b) = (best - step, best + step);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let (x1, x2) = (b - g * (b - a), a + g * (b - a));
            if f(x1) >= f(x2) {
                b = x2;
            } else {
                a = x1;
            }
        }
        let l = 0.5 * (a + b);
        if f(l) >= fbest {
            (l, f(l))
        } else {
            (best, fbest)
        }
    }

    /// f_l(l̃) and d f_l / d l̃ (right-sided at a knot; see the module notes).
    #[inline]
    pub fn eval(&self, l: f64) -> (f64, f64) {
        match *self {
            ForceLength::AsymmetricGaussian { c } => asymmetric_gaussian(&c, l),
            ForceLength::ThelenGaussian { gamma } => thelen_gaussian(gamma, l),
            ForceLength::Ghj { knots } => ghj(&knots, l),
            ForceLength::Otten {
                fm,
                lm,
                beta,
                omega,
                rho,
            } => otten(fm, lm, beta, omega, rho, l),
            ForceLength::Kaufman {
                fm,
                lm,
                ia,
                ak,
                bk,
                ck,
            } => kaufman(fm, lm, ia, ak, bk, ck, l),
            ForceLength::Polynomial { b, lo, hi } => polynomial(&b, lo, hi, l),
            ForceLength::CubicSpline { knots, m } => cubic_spline(&knots, &m, l),
            ForceLength::Bezier { p } => bezier(&p, l),
        }
    }

    /// Lengths where the curve is not differentiable (its knots and joins), for tests.
    pub fn kinks(&self) -> Vec<f64> {
        match *self {
            ForceLength::Ghj { knots } => knots.iter().map(|k| k.0).collect(),
            ForceLength::CubicSpline { knots, .. } => vec![knots[0].0, knots[4].0],
            ForceLength::Bezier { p } => [0, 1, 3, 5, 7, 8].iter().map(|&i| p[i].0).collect(),
            ForceLength::Polynomial { lo, hi, .. } => vec![lo, hi],
            _ => vec![],
        }
    }
}

/// A force-length curve the unit physics evaluates: value and slope at l̃.
pub trait Curve<T> {
    fn eval(&self, l: T) -> (T, T);
}

impl Curve<f64> for ForceLength {
    #[inline(always)]
    fn eval(&self, l: f64) -> (f64, f64) {
        ForceLength::eval(self, l)
    }
}

/// The curve that the lane path evaluates: the asymmetric Gaussian (eq. 3.7), the default, with
/// each coefficient a lane. The other curves (piecewise, searched or powered) step on the scalar
/// path (`env::Batch` with `lanes`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AsymmetricGaussian<T> {
    pub c: [T; 5],
}

impl AsymmetricGaussian<F64x4> {
    /// The lanes of four curves, `None` unless all four are asymmetric Gaussians.
    pub fn lanes(f: [&ForceLength; LANES]) -> Option<Self> {
        let mut c = [[0.0; LANES]; 5];
        for (i, f) in f.iter().enumerate() {
            let ForceLength::AsymmetricGaussian { c: ci } = f else {
                return None;
            };
            for j in 0..5 {
                c[j][i] = ci[j];
            }
        }
        Some(AsymmetricGaussian { c: c.map(F64x4) })
    }
}

impl<T: Real> Curve<T> for AsymmetricGaussian<T> {
    #[inline(always)]
    fn eval(&self, l: T) -> (T, T) {
        asymmetric_gaussian(&self.c, l)
    }
}

/// f_l(l̃) and its slope for the asymmetric Gaussian, eq. 3.7 (slope eq. D.8).
#[inline(always)]
fn asymmetric_gaussian<T: Real>(c: &[T; 5], l: T) -> (T, T) {
    let w = c[3] + c[4] * l;
    let z = (l - c[2]) / w;
    let e = (-z * z).exp();
    let f = -c[0] + c[1] * e;
    let zero = T::splat(0.0);
    if_else(
        f.le(zero),
        || (zero, zero),
        // eq. D.8: d/dl of the exponent's argument is (c3 + c2 c4)/w².
        || {
            (
                f,
                T::splat(-2.0) * c[1] * e * z * (c[3] + c[2] * c[4]) / (w * w),
            )
        },
    )
}

/// f_l(l̃) and its slope for Thelen (2003)'s Gaussian.
#[inline]
fn thelen_gaussian(gamma: f64, l: f64) -> (f64, f64) {
    let d = l - 1.0;
    let f = (-d * d / gamma).exp();
    (f, -2.0 * d / gamma * f)
}

/// f_l(l̃) and its slope for the GHJ curve, eq. 3.2: piecewise linear through five knots.
#[inline]
fn ghj(knots: &[(f64, f64); 5], l: f64) -> (f64, f64) {
    for k in 0..4 {
        let (l0, f0) = knots[k];
        let (l1, f1) = knots[k + 1];
        if l >= l0 && l < l1 {
            let slope = (f1 - f0) / (l1 - l0);
            return (f0 + slope * (l - l0), slope);
        }
    }
    (0.0, 0.0)
}

/// f_l(l̃) and its slope for eq. 3.3 (Otten 1987).
#[inline]
fn otten(fm: f64, lm: f64, beta: f64, omega: f64, rho: f64, l: f64) -> (f64, f64) {
    if l <= 0.0 {
        return (0.0, 0.0);
    }
    // eq. 3.3: x = ((l/l_m)^β − 1)/ω, f = f_m exp(−|x|^ρ).
    let r = l / lm;
    let x = (r.powf(beta) - 1.0) / omega;
    let dx = beta * r.powf(beta - 1.0) / (lm * omega);
    let ax = x.abs();
    let f = fm * (-ax.powf(rho)).exp();
    let df = if ax == 0.0 {
        0.0
    } else {
        -f * rho * ax.powf(rho - 1.0) * x.signum() * dx
    };
    (f, df)
}

/// f_l(l̃) and its slope for eq. 3.4 (Kaufman et al. 1989).
#[inline]
fn kaufman(fm: f64, lm: f64, ia: f64, ak: f64, bk: f64, ck: f64, l: f64) -> (f64, f64) {
    if l <= 0.0 {
        return (0.0, 0.0);
    }
    let r = l / lm;
    // eq. 3.4: x is the Gaussian's argument, dx its slope in l.
    let (x, dx) = if ia < 1.0 {
        let beta = ak * (1.0 - 1.0 / ia);
        let omega = bk * (1.0 - ia);
        (
            (r.powf(beta) - 1.0) / omega,
            beta * r.powf(beta - 1.0) / (lm * omega),
        )
    } else {
        (ck * r.ln(), ck / l)
    };
    let f = fm * (-x * x).exp();
    (f, -2.0 * x * dx * f)
}

/// f_l(l̃) and its slope for the quartic of eq. 3.5 between its hump's edges.
#[inline]
fn polynomial(b: &[f64; 5], lo: f64, hi: f64, l: f64) -> (f64, f64) {
    // Held at its value beyond the hump's edges (0 at a root; at a local minimum the
    // quartic's own value, where its slope is zero, so the curve stays C¹ there).
    let (f, df) = poly(b, l.clamp(lo, hi));
    if f <= 0.0 || l <= lo || l >= hi {
        return (f.max(0.0), 0.0);
    }
    (f, df)
}

/// f_l(l̃) and its slope for the natural cubic spline through the GHJ knots (§3.2.5).
#[inline]
fn cubic_spline(knots: &[(f64, f64); 5], m: &[f64; 5], l: f64) -> (f64, f64) {
    for k in 0..4 {
        let (l0, f0) = knots[k];
        let (l1, f1) = knots[k + 1];
        if l >= l0 && l < l1 {
            // Press (2007) eq. 3.3.3 and its derivative eq. 3.3.5.
            let h = l1 - l0;
            let a = (l1 - l) / h;
            let bb = 1.0 - a;
            let f = a * f0
                + bb * f1
                + ((a * a * a - a) * m[k] + (bb * bb * bb - bb) * m[k + 1]) * h * h / 6.0;
            if f < 0.0 {
                return (0.0, 0.0);
            }
            let df = (f1 - f0) / h - (3.0 * a * a - 1.0) / 6.0 * h * m[k]
                + (3.0 * bb * bb - 1.0) / 6.0 * h * m[k + 1];
            return (f, df);
        }
    }
    (0.0, 0.0)
}

/// f_l(l̃) and its slope for the joined Bézier curves of eq. 3.6 on nine control points.
#[inline]
fn bezier(p: &[(f64, f64); 9], l: f64) -> (f64, f64) {
    if !(l >= p[0].0 && l < p[8].0) {
        return (0.0, 0.0);
    }
    // eq. 3.6 a) and c): the linear end sections.
    for (i, j) in [(0, 1), (7, 8)] {
        if l >= p[i].0 && l < p[j].0 {
            let slope = (p[j].1 - p[i].1) / (p[j].0 - p[i].0);
            return (p[i].1 + slope * (l - p[i].0), slope);
        }
    }
    // eq. 3.6 b): quadratic on (p_{2i}, p_{2i+1}, p_{2i+2}); solve l(t) = l for t.
    for s in 0..3 {
        let (q0, q1, q2) = (p[2 * s + 1], p[2 * s + 2], p[2 * s + 3]);
        if l >= q0.0 && l < q2.0 {
            let a = q0.0 - 2.0 * q1.0 + q2.0;
            let b = 2.0 * (q1.0 - q0.0);
            let c = q0.0 - l;
            let disc = (b * b - 4.0 * a * c).max(0.0);
            let t = (-2.0 * c / (b + disc.sqrt())).clamp(0.0, 1.0);
            let u = 1.0 - t;
            let f = u * u * q0.1 + 2.0 * t * u * q1.1 + t * t * q2.1;
            let dl = 2.0 * u * (q1.0 - q0.0) + 2.0 * t * (q2.0 - q1.0);
            let df = 2.0 * u * (q1.1 - q0.1) + 2.0 * t * (q2.1 - q1.1);
            return (f, df / dl);
        }
    }
    (0.0, 0.0)
}
