//! Active force-length relationship f_l(l̃), with l̃ = l_m / l_m0 (chapter 3).
//!
//! The default is the asymmetric Gaussian of eq. 3.7 with the sarcomere fit of §A.2.0.4, normalised
//! by its optimal force f_m = 2.300 and optimal length l_m = 2.052 so that f_l(1) ≈ 1. The curve is
//! pluggable: Thelen's (2003) Gaussian and the Gordon-Huxley-Julian diagram (eq. 3.2, §A.2.0.1) are
//! offered too. Every curve is clipped at zero.

/// A normalised active force-length curve: value and slope d f_l / d l̃.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceLength {
    /// eq. 3.7: f = −c0 + c1 exp(−((l̃ − c2)/(c3 + c4 l̃))²), clipped at 0.
    AsymmetricGaussian { c: [f64; 5] },
    /// Thelen (2003): f = exp(−(l̃ − 1)²/γ).
    ThelenGaussian { gamma: f64 },
    /// eq. 3.2: piecewise linear through five knots (l̃_k, f_k), zero outside.
    Ghj { knots: [(f64, f64); 5] },
}

/// §A.2.0.4 sarcomere fit, normalised: f_m = 2.300, l_m = 2.052 (µm).
const AG_FM: f64 = 2.300;
const AG_LM: f64 = 2.052;

/// §A.2.0.1 GHJ fit: d_1..d_5 (µm) and f_a, f_b.
const GHJ_D: [f64; 5] = [1.157, 0.525, 0.266, 0.276, 1.420];
const GHJ_FA: f64 = 1.949;
const GHJ_FB: f64 = 0.296;

impl Default for ForceLength {
    fn default() -> Self {
        Self::asymmetric_gaussian()
    }
}

impl ForceLength {
    /// eq. 3.7 with §A.2.0.4's coefficients in units of l / l_m0 and f / f_m0.
    pub fn asymmetric_gaussian() -> Self {
        ForceLength::AsymmetricGaussian {
            c: [
                0.144 / AG_FM,
                2.437 / AG_FM,
                2.041 / AG_LM,
                0.474 / AG_LM,
                0.200,
            ],
        }
    }

    /// Thelen (2003) Gaussian with shape factor γ = 0.45.
    pub fn thelen() -> Self {
        ForceLength::ThelenGaussian { gamma: 0.45 }
    }

    /// GHJ diagram (eq. 3.2) of §A.2.0.1, normalised: lengths by the plateau's centre
    /// (l_3 + l_4)/2 = 2.086 µm, forces by the plateau force f_a + f_b = 2.245.
    pub fn ghj() -> Self {
        let mut l = [0.0; 5];
        let mut acc = 0.0;
        for (k, d) in GHJ_D.iter().enumerate() {
            acc += d;
            l[k] = acc;
        }
        let l_opt = 0.5 * (l[2] + l[3]);
        let f_max = GHJ_FA + GHJ_FB;
        let f = [0.0, GHJ_FA, f_max, f_max, 0.0];
        let mut knots = [(0.0, 0.0); 5];
        for k in 0..5 {
            knots[k] = (l[k] / l_opt, f[k] / f_max);
        }
        ForceLength::Ghj { knots }
    }

    /// Curve by name: "asymmetric_gaussian", "thelen" or "ghj".
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "asymmetric_gaussian" => Some(Self::asymmetric_gaussian()),
            "thelen" => Some(Self::thelen()),
            "ghj" => Some(Self::ghj()),
            _ => None,
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            ForceLength::AsymmetricGaussian { .. } => "asymmetric_gaussian",
            ForceLength::ThelenGaussian { .. } => "thelen",
            ForceLength::Ghj { .. } => "ghj",
        }
    }

    /// f_l(l̃) and d f_l / d l̃.
    #[inline]
    pub fn eval(&self, l: f64) -> (f64, f64) {
        match *self {
            ForceLength::AsymmetricGaussian { c } => {
                let w = c[3] + c[4] * l;
                let z = (l - c[2]) / w;
                let e = (-z * z).exp();
                let f = -c[0] + c[1] * e;
                if f <= 0.0 {
                    return (0.0, 0.0);
                }
                // eq. D.8: d/dl of the exponent's argument is (c3 + c2 c4)/w².
                let df = -2.0 * c[1] * e * z * (c[3] + c[2] * c[4]) / (w * w);
                (f, df)
            }
            ForceLength::ThelenGaussian { gamma } => {
                let d = l - 1.0;
                let f = (-d * d / gamma).exp();
                (f, -2.0 * d / gamma * f)
            }
            ForceLength::Ghj { knots } => {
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
        }
    }
}
