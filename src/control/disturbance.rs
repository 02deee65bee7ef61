//! Disturbance torque T_d (§7.2.4): white noise through a first-order low-pass filter with time
//! constant τ_n = 0.2 s, i.e. an Ornstein-Uhlenbeck process dT = −T/τ_n dt + σ sqrt(2/τ_n) dW.
//!
//! It is advanced with its exact transition T(t + Δ) = φ T(t) + σ sqrt(1 − φ²) ξ, φ = exp(−Δ/τ_n),
//! so its statistics (stationary standard deviation σ, correlation time τ_n) do not depend on the
//! step. The thesis gives a gain k_n = 2 on unit white noise and "a maximum random disturbance
//! torque amplitude of roughly ±2 N m" (Masani et al. 2006); with σ = 0.64 N m the median peak
//! |T_d| over 10 s is 3.13σ ≈ 2.0 N m, so that is the default.

use rand::Rng;

/// Default stationary standard deviation σ (N m): median 10-s peak ≈ 2 N m (§7.2.4).
pub const DEFAULT_STD: f64 = 0.64;
/// Default filter time constant τ_n (s), §7.2.4.
pub const DEFAULT_TAU: f64 = 0.2;

/// A standard normal draw (Box-Muller), from two uniform draws of the env's stream.
#[inline]
pub fn standard_normal<R: Rng>(rng: &mut R) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The Ornstein-Uhlenbeck disturbance torque (N m, positive forward).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disturbance {
    /// Stationary standard deviation σ (N m).
    pub std: f64,
    /// Time constant τ_n (s).
    pub tau: f64,
    pub value: f64,
}

impl Disturbance {
    /// A process started from its stationary distribution.
    pub fn stationary<R: Rng>(std: f64, tau: f64, rng: &mut R) -> Self {
        let value = if std > 0.0 {
            std * standard_normal(rng)
        } else {
            0.0
        };
        Disturbance { std, tau, value }
    }

    /// Advance by Δ seconds with the exact transition.
    #[inline]
    pub fn advance<R: Rng>(&mut self, dt: f64, rng: &mut R) {
        if self.std <= 0.0 {
            self.value = 0.0;
            return;
        }
        let phi = (-dt / self.tau).exp();
        self.value = phi * self.value + self.std * (1.0 - phi * phi).sqrt() * standard_normal(rng);
    }
}
