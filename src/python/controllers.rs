//! Controllers for `Model.simulate`: a dimension-free description, turned into the core's
//! fixed-size `Controller` (with shape checks) when a model simulates it.

use nalgebra::{SMatrix, SVector};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::arrays::{check_finite, vec1, In};
use crate::control::{Controller, SwitchingLaw};

/// The switching law of eq. 6.1: s = H(k_p(θ − θ_ref − θ_0) + k_d θ̇).
#[pyclass(
    name = "SwitchingLaw",
    module = "swaygym._core",
    frozen,
    from_py_object
)]
#[derive(Clone, Copy)]
pub struct PySwitchingLaw {
    pub law: SwitchingLaw,
}

#[pymethods]
impl PySwitchingLaw {
    #[new]
    #[pyo3(signature = (kp, kd, theta0))]
    fn new(kp: f64, kd: f64, theta0: f64) -> PyResult<Self> {
        check_finite("(kp, kd, theta0)", [kp, kd, theta0].iter())?;
        Ok(PySwitchingLaw {
            law: SwitchingLaw { kp, kd, theta0 },
        })
    }

    /// Ch. 6's GA fit: k_p = 1.264, k_d = 1.57, θ_0 = −0.0011 rad (§6.1.4).
    #[staticmethod]
    fn ga_fit() -> Self {
        PySwitchingLaw {
            law: SwitchingLaw::GA_FIT,
        }
    }

    /// Table B.3's parameters: k_p = 0.92, k_d = 0.23, with Ch. 6's θ_0.
    #[staticmethod]
    fn table_b3() -> Self {
        PySwitchingLaw {
            law: SwitchingLaw::TABLE_B3,
        }
    }

    #[getter]
    fn kp(&self) -> f64 {
        self.law.kp
    }
    #[getter]
    fn kd(&self) -> f64 {
        self.law.kd
    }
    #[getter]
    fn theta0(&self) -> f64 {
        self.law.theta0
    }

    /// s (0.0 or 1.0) at θ (rad), θ̇ (rad/s) about the reference angle θ_ref (rad).
    #[pyo3(signature = (theta, omega, theta_ref=0.0))]
    fn __call__(&self, theta: f64, omega: f64, theta_ref: f64) -> f64 {
        self.law.switch(theta, omega, theta_ref)
    }

    fn __repr__(&self) -> String {
        format!(
            "SwitchingLaw(kp={}, kd={}, theta0={})",
            self.law.kp, self.law.kd, self.law.theta0
        )
    }
}

#[derive(Clone)]
enum Kind {
    Constant,
    Linear,
    Gated(SwitchingLaw, usize),
}

/// A feedback law: `Controller.constant(u)`, `Controller.linear(x_e, u_e, K)` or
/// `Controller.gated(x_e, u_e, K, law, gated=0)`.
#[pyclass(name = "Controller", module = "swaygym._core", frozen, from_py_object)]
#[derive(Clone)]
pub struct PyController {
    kind: Kind,
    x_e: Vec<f64>,
    u_e: Vec<f64>,
    /// K, row-major (m x n).
    k: Vec<f64>,
}

fn linear_parts(x_e: In<'_>, u_e: In<'_>, k: In<'_>) -> PyResult<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let (x_e, u_e) = (vec1("x_e", &x_e)?, vec1("u_e", &u_e)?);
    let kv = k.as_array();
    if kv.shape() != [u_e.len(), x_e.len()] {
        return Err(PyValueError::new_err(format!(
            "K has shape ({}, {}), expected (len(u_e), len(x_e)) = ({}, {})",
            kv.shape()[0],
            kv.shape()[1],
            u_e.len(),
            x_e.len()
        )));
    }
    let kflat: Vec<f64> = kv.iter().copied().collect();
    check_finite("K", kflat.iter())?;
    Ok((x_e, u_e, kflat))
}

#[pymethods]
impl PyController {
    /// Constant excitation u (open loop).
    #[staticmethod]
    fn constant(u: In<'_>) -> PyResult<Self> {
        Ok(PyController {
            kind: Kind::Constant,
            x_e: vec![],
            u_e: vec1("u", &u)?,
            k: vec![],
        })
    }

    /// u = u_e − K(x − x_e), clipped to [0, 1].
    #[staticmethod]
    fn linear(x_e: In<'_>, u_e: In<'_>, k: In<'_>) -> PyResult<Self> {
        let (x_e, u_e, k) = linear_parts(x_e, u_e, k)?;
        Ok(PyController {
            kind: Kind::Linear,
            x_e,
            u_e,
            k,
        })
    }

    /// Linear feedback with muscle `gated`'s excitation switched by `law` about θ_ref = x_e[0].
    #[staticmethod]
    #[pyo3(signature = (x_e, u_e, k, law, gated=0))]
    fn gated(
        x_e: In<'_>,
        u_e: In<'_>,
        k: In<'_>,
        law: PySwitchingLaw,
        gated: usize,
    ) -> PyResult<Self> {
        let (x_e, u_e, k) = linear_parts(x_e, u_e, k)?;
        if gated >= u_e.len() {
            return Err(PyValueError::new_err(format!(
                "gated = {gated} is not a muscle index (the controller has {} muscles)",
                u_e.len()
            )));
        }
        Ok(PyController {
            kind: Kind::Gated(law.law, gated),
            x_e,
            u_e,
            k,
        })
    }
}

impl PyController {
    /// The core controller for a model with M muscles and N states.
    pub fn to_core<const M: usize, const N: usize>(&self) -> PyResult<Controller<M, N>> {
        if self.u_e.len() != M || (!matches!(self.kind, Kind::Constant) && self.x_e.len() != N) {
            return Err(PyValueError::new_err(format!(
                "the controller is for {} muscles and {} states, the model has {M} and {N}",
                self.u_e.len(),
                self.x_e.len()
            )));
        }
        let u_e = SVector::<f64, M>::from_column_slice(&self.u_e);
        if matches!(self.kind, Kind::Constant) {
            return Ok(Controller::Constant(u_e));
        }
        let x_e = SVector::<f64, N>::from_column_slice(&self.x_e);
        let k = SMatrix::<f64, M, N>::from_row_slice(&self.k);
        Ok(match self.kind {
            Kind::Constant => unreachable!(),
            Kind::Linear => Controller::Linear { x_e, u_e, k },
            Kind::Gated(law, gated) => Controller::Gated {
                x_e,
                u_e,
                k,
                law,
                gated,
            },
        })
    }
}
