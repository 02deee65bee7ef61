//! The Butcher tableaus: stiffly accurate SDIRK methods (backward Euler, Alexander's SDIRK2 and
//! SDIRK3) and the Rosenbrock method Rodas3.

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

/// Backward Euler: 1 stage, order 1, L-stable.
pub const BACKWARD_EULER: Tableau = Tableau {
    stages: 1,
    a: [[1.0, 0.0, 0.0], [0.0; 3], [0.0; 3]],
    gamma: 1.0,
    order: 1,
    name: "backward_euler",
};

/// Alexander's 2-stage SDIRK, γ = 1 − 1/√2: order 2, L-stable, stiffly accurate.
pub fn sdirk2() -> Tableau {
    let g = 1.0 - std::f64::consts::FRAC_1_SQRT_2;
    Tableau {
        stages: 2,
        a: [[g, 0.0, 0.0], [1.0 - g, g, 0.0], [0.0; 3]],
        gamma: g,
        order: 2,
        name: "sdirk2",
    }
}

/// Alexander's 3-stage SDIRK, γ ≈ 0.4358665: order 3, L-stable, stiffly accurate.
pub fn sdirk3() -> Tableau {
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
        name: "sdirk3",
    }
}
