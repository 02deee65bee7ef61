//! `swaygym.Model`: the three variants behind one class.

use nalgebra::SVector;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::arrays::{self, from_smatrix, from_svector, rows, svector, In, Mat};
use super::controllers::PyController;
use super::{integrator_options, set_params, to_py};
use crate::control::SimConfig;
use crate::model::Equilibrium;
use crate::model::{fiber, Model, ModelSize, THETA};
use crate::model::{ModelConfig, Variant};
use crate::muscle::Branch;
use crate::solve::{IntegratorOptions, StepStats};

enum Any {
    Single(Box<Model<1, 4>>),
    Pair(Box<Model<2, 6>>),
}

/// Run `$body` with `$m` bound to the concrete model and `$M`, `$N` to its sizes.
macro_rules! dispatch {
    ($self:expr, $m:ident, $M:ident, $N:ident => $body:expr) => {
        match &$self.model {
            Any::Single($m) => {
                #[allow(dead_code)]
                const $M: usize = 1;
                #[allow(dead_code)]
                const $N: usize = 4;
                $body
            }
            Any::Pair($m) => {
                #[allow(dead_code)]
                const $M: usize = 2;
                #[allow(dead_code)]
                const $N: usize = 6;
                $body
            }
        }
    };
}

/// An equilibrium: `state`, `excitation` and ankle `torque` (N m).
#[pyclass(name = "Equilibrium", module = "swaygym._core", frozen)]
pub struct PyEquilibrium {
    state: Vec<f64>,
    excitation: Vec<f64>,
    torque: f64,
}

impl<const M: usize, const N: usize> From<Equilibrium<M, N>> for PyEquilibrium {
    fn from(e: Equilibrium<M, N>) -> Self {
        PyEquilibrium {
            state: e.state.iter().copied().collect(),
            excitation: e.excitation.iter().copied().collect(),
            torque: e.torque,
        }
    }
}

#[pymethods]
impl PyEquilibrium {
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.state)
    }
    #[getter]
    fn excitation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.excitation)
    }
    #[getter]
    fn torque(&self) -> f64 {
        self.torque
    }
    fn __repr__(&self) -> String {
        format!(
            "Equilibrium(theta={:.4} deg, excitation={:?}, torque={:.3} N m)",
            self.state[THETA].to_degrees(),
            self.excitation,
            self.torque
        )
    }
}

/// The musculoskeletal model of the thesis: "SOL", "MG" or "MG+SOL". Any parameter as a keyword.
#[pyclass(name = "Model", module = "swaygym._core", frozen)]
pub struct PyModel {
    model: Any,
    config: ModelConfig,
    options: IntegratorOptions,
}

fn check_excitation<const M: usize>(u: &SVector<f64, M>) -> PyResult<()> {
    for (i, v) in u.iter().enumerate() {
        if !(0.0..=1.0).contains(v) {
            return Err(PyValueError::new_err(format!(
                "u[{i}] = {v} is outside [0, 1]: excitations passed to the model must be in [0, 1]"
            )));
        }
    }
    Ok(())
}

/// The work counters as a dict (`Model.simulate`'s `stats`, `Batch.stats()`).
pub(super) fn stats_dict<'py>(py: Python<'py>, s: &StepStats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("steps", s.steps)?;
    d.set_item("residuals", s.residuals)?;
    d.set_item("jacobians", s.jacobians)?;
    d.set_item("splits", s.splits)?;
    d.set_item("failures", s.failures)?;
    d.set_item("projections", s.projections)?;
    Ok(d)
}

fn simulate_with<'py, const M: usize, const N: usize>(
    py: Python<'py>,
    m: &Model<M, N>,
    controller: &PyController,
    y0: &In<'py>,
    cfg: &SimConfig,
) -> PyResult<Bound<'py, PyDict>>
where
    Model<M, N>: ModelSize<M, N>,
{
    let c = controller.to_core::<M, N>()?;
    let y0 = svector::<N>("y0", y0)?;
    let tr = py.detach(|| m.simulate(&c, y0, cfg)).map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("t", numpy::IntoPyArray::into_pyarray(tr.t, py))?;
    d.set_item("state", rows(py, &tr.state))?;
    d.set_item("excitation", rows(py, &tr.excitation))?;
    d.set_item("switch", numpy::IntoPyArray::into_pyarray(tr.switch, py))?;
    d.set_item(
        "ankle_torque",
        numpy::IntoPyArray::into_pyarray(tr.ankle_torque, py),
    )?;
    d.set_item(
        "toppling_torque",
        numpy::IntoPyArray::into_pyarray(tr.toppling_torque, py),
    )?;
    d.set_item(
        "disturbance",
        numpy::IntoPyArray::into_pyarray(tr.disturbance, py),
    )?;
    d.set_item("tendon_force", rows(py, &tr.tendon_force))?;
    d.set_item("moment_arm", rows(py, &tr.moment_arm))?;
    d.set_item("tendon_length", rows(py, &tr.tendon_length))?;
    d.set_item("fell", tr.fell)?;
    d.set_item("stats", stats_dict(py, &tr.stats)?)?;
    Ok(d)
}

#[pymethods]
impl PyModel {
    // As for `Batch`: the integrator defaults are the core's, spelled out in the text signature.
    #[new]
    #[pyo3(signature = (variant="MG+SOL", *, force_length=None,
                        method=IntegratorOptions::DEFAULT.method.name(),
                        max_step=IntegratorOptions::DEFAULT.max_step, **params),
           text_signature = "(variant='MG+SOL', *, force_length='asymmetric_gaussian', \
                             method='sdirk3', max_step=0.01, **params)")]
    fn new(
        variant: &str,
        force_length: Option<&Bound<'_, PyAny>>,
        method: &str,
        max_step: f64,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let variant = Variant::by_name(variant).map_err(to_py)?;
        let mut config = ModelConfig::new(variant);
        // None is the core's default curve (the text signature spells its name).
        if let Some(value) = force_length {
            let names = super::force_length::names(value)?;
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            config.set_force_length(&names).map_err(to_py)?;
        }
        let options = integrator_options(method, max_step)?;
        set_params(&mut config, params, |name| name.to_string())?;
        let model = match variant {
            Variant::MgSol => Any::Pair(Box::new(config.build_pair().map_err(to_py)?)),
            _ => Any::Single(Box::new(config.build_single().map_err(to_py)?)),
        };
        let config = config.tuned().map_err(to_py)?;
        Ok(PyModel {
            model,
            config,
            options,
        })
    }

    #[getter]
    fn variant(&self) -> &'static str {
        self.config.variant.name()
    }

    /// Names of the state components, in order.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.config.variant.state_names()
    }

    /// Muscle names in excitation order.
    #[getter]
    fn muscles(&self) -> Vec<&'static str> {
        self.config.variant.muscles().to_vec()
    }

    /// Every parameter after the §4.3.1.5 tuning, by its keyword name.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, value) in self.config.params() {
            d.set_item(name, value)?;
        }
        d.set_item(
            "force_length",
            super::force_length::report(py, &self.config)?,
        )?;
        d.set_item("method", self.options.method.name())?;
        d.set_item("max_step", self.options.max_step)?;
        Ok(d)
    }

    /// I_a (kg m²) and ḡ (N m) of eq. 4.4.
    #[getter]
    fn inertia(&self) -> f64 {
        dispatch!(self, m, M, N => m.body.inertia)
    }
    #[getter]
    fn gbar(&self) -> f64 {
        dispatch!(self, m, M, N => m.body.gbar)
    }

    /// dy/dt of the implicit model at state y and excitation u (in [0, 1]).
    #[pyo3(signature = (y, u, disturbance=0.0))]
    fn derivatives<'py>(
        &self,
        py: Python<'py>,
        y: In<'py>,
        u: In<'py>,
        disturbance: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        arrays::check_finite("disturbance", [disturbance].iter())?;
        dispatch!(self, m, M, N => {
            let y = svector::<N>("y", &y)?;
            let u = svector::<M>("u", &u)?;
            check_excitation(&u)?;
            let k = m.derivatives(&y, &u, disturbance).map_err(to_py)?;
            Ok(from_svector(py, &k))
        })
    }

    /// The residual F(ẏ, y, u) of the implicit model (eqs. 5.2-5.5 / 5.8-5.13).
    #[pyo3(signature = (ydot, y, u, disturbance=0.0))]
    fn residual<'py>(
        &self,
        py: Python<'py>,
        ydot: In<'py>,
        y: In<'py>,
        u: In<'py>,
        disturbance: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        dispatch!(self, m, M, N => {
            let k = svector::<N>("ydot", &ydot)?;
            let y = svector::<N>("y", &y)?;
            let u = svector::<M>("u", &u)?;
            check_excitation(&u)?;
            Ok(from_svector(py, &m.residual(&k, &y, &u, disturbance)))
        })
    }

    /// Analytic Jacobians (F_ydot, F_y, F_u) of the residual.
    #[pyo3(signature = (ydot, y, u, branch="auto"))]
    fn residual_jacobian<'py>(
        &self,
        py: Python<'py>,
        ydot: In<'py>,
        y: In<'py>,
        u: In<'py>,
        branch: &str,
    ) -> PyResult<(Mat<'py>, Mat<'py>, Mat<'py>)> {
        let branch = parse_branch(branch)?;
        dispatch!(self, m, M, N => {
            let k = svector::<N>("ydot", &ydot)?;
            let y = svector::<N>("y", &y)?;
            let u = svector::<M>("u", &u)?;
            check_excitation(&u)?;
            let r = m.residual_jacobian(&k, &y, &u, 0.0, branch);
            Ok((from_smatrix(py, &r.f_k), from_smatrix(py, &r.f_y), from_smatrix(py, &r.f_u)))
        })
    }

    /// Equilibrium at activation `a`: the muscle's own (one muscle, eqs. 5.6-5.7) or the MG's
    /// with equal relative fibre lengths (MG+SOL, eqs. 5.14-5.17).
    fn equilibrium(&self, a: f64) -> PyResult<PyEquilibrium> {
        match &self.model {
            Any::Single(m) => Ok(m.equilibrium(a).map_err(to_py)?.into()),
            Any::Pair(m) => Ok(m.equilibrium(a).map_err(to_py)?.into()),
        }
    }

    /// MG+SOL equilibrium with both activations given (eqs. 5.14-5.16, no eq. 5.17).
    fn equilibrium_activations(&self, a_mg: f64, a_sol: f64) -> PyResult<PyEquilibrium> {
        match &self.model {
            Any::Pair(m) => Ok(m
                .equilibrium_activations(a_mg, a_sol)
                .map_err(to_py)?
                .into()),
            Any::Single(_) => Err(PyValueError::new_err(
                "equilibrium_activations needs the \"MG+SOL\" variant",
            )),
        }
    }

    /// (A, B) of the linearisation at state y and excitation u. `branch` ("activation",
    /// "deactivation" or "auto") picks the side of eq. 4.15 where u = a.
    #[pyo3(signature = (y, u, branch="activation"))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        y: In<'py>,
        u: In<'py>,
        branch: &str,
    ) -> PyResult<(Mat<'py>, Mat<'py>)> {
        let branch = parse_branch(branch)?;
        dispatch!(self, m, M, N => {
            let y = svector::<N>("y", &y)?;
            let u = svector::<M>("u", &u)?;
            check_excitation(&u)?;
            let l = m.linearize(&y, &u, branch).map_err(to_py)?;
            Ok((from_smatrix(py, &l.a), from_smatrix(py, &l.b)))
        })
    }

    /// Left-hand side of condition 7.17, ∂(Σ f_t r)/∂θ − ḡ cos θ at fixed fibre lengths (N m/rad):
    /// positive where a static feedback without θ̇ could stabilise the equilibrium at state y.
    fn condition_7_17(&self, y: In<'_>) -> PyResult<f64> {
        dispatch!(self, m, M, N => {
            let y = svector::<N>("y", &y)?;
            Ok(m.condition_7_17(&y))
        })
    }

    /// Ankle torque Σ f_m0 f_t r (N m) at state y.
    fn ankle_torque(&self, y: In<'_>) -> PyResult<f64> {
        dispatch!(self, m, M, N => {
            let y = svector::<N>("y", &y)?;
            Ok(m.ankle_torque(&y))
        })
    }

    /// Tendon force (N), moment arm (m), tendon and muscle-tendon lengths (m) per muscle at y.
    fn muscle_quantities<'py>(&self, py: Python<'py>, y: In<'py>) -> PyResult<Bound<'py, PyDict>> {
        dispatch!(self, m, M, N => {
            let y = svector::<N>("y", &y)?;
            let d = PyDict::new(py);
            let ev: Vec<_> = (0..M).map(|i| m.units[i].eval(y[THETA], y[fiber::<M>(i)], 0.0, 0.0)).collect();
            d.set_item("tendon_force", ev.iter().map(|e| e.tendon_force).collect::<Vec<_>>())?;
            d.set_item("moment_arm", ev.iter().map(|e| e.moment_arm).collect::<Vec<_>>())?;
            d.set_item("tendon_length", ev.iter().map(|e| e.tendon_length).collect::<Vec<_>>())?;
            d.set_item("mt_length", ev.iter().map(|e| e.mt_length).collect::<Vec<_>>())?;
            Ok(d)
        })
    }

    /// Integrate from y0 under the excitations u (T x M, one row per interval of dt seconds,
    /// held constant), returning the (T + 1) x N states and the integrator's work counters.
    #[pyo3(signature = (y0, u, dt, disturbance=None))]
    fn integrate<'py>(
        &self,
        py: Python<'py>,
        y0: In<'py>,
        u: In<'py>,
        dt: f64,
        disturbance: Option<In<'py>>,
    ) -> PyResult<(Mat<'py>, Bound<'py, PyDict>)> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PyValueError::new_err(format!(
                "dt = {dt} must be finite and > 0"
            )));
        }
        let opts = self.options;
        dispatch!(self, m, M, N => {
            let y0 = svector::<N>("y0", &y0)?;
            let uv = u.as_array();
            if uv.ndim() != 2 || uv.shape()[1] != M {
                return Err(PyValueError::new_err(format!(
                    "u has shape {:?}, expected (T, {M})", uv.shape()
                )));
            }
            let us: Vec<SVector<f64, M>> = (0..uv.shape()[0])
                .map(|t| SVector::<f64, M>::from_fn(|i, _| uv[[t, i]]))
                .collect();
            for (t, row) in us.iter().enumerate() {
                check_excitation(row).map_err(|e| PyValueError::new_err(format!("row {t}: {e}")))?;
            }
            let td: Vec<f64> = match &disturbance {
                Some(d) => {
                    let d = arrays::vec1("disturbance", d)?;
                    if d.len() != us.len() {
                        return Err(PyValueError::new_err(format!(
                            "disturbance has length {}, expected {}", d.len(), us.len()
                        )));
                    }
                    d
                }
                None => vec![0.0; us.len()],
            };
            let (states, stats) = py.detach(|| {
                let mut z = m.integrand(y0, &opts);
                let mut stats = StepStats::default();
                let mut out = Vec::with_capacity(us.len() + 1);
                out.push(z.y);
                for (row, td) in us.iter().zip(&td) {
                    m.advance(&mut z, row, *td, dt, &opts, &mut stats);
                    out.push(z.y);
                }
                (out, stats)
            });
            Ok((rows(py, &states), stats_dict(py, &stats)?))
        })
    }

    /// Closed-loop simulation of `controller` from y0 with zero-order hold at `dt`, optional
    /// feedback `delay` (s) and disturbance torque of stationary std `disturbance_std` (N m).
    #[pyo3(signature = (controller, y0, duration=5.0, *, dt=0.01, delay=0.0, disturbance_std=0.0,
                        disturbance_tau=0.2, seed=0, fall_min=-0.035, fall_max=0.26))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        controller: &PyController,
        y0: In<'py>,
        duration: f64,
        dt: f64,
        delay: f64,
        disturbance_std: f64,
        disturbance_tau: f64,
        seed: u64,
        fall_min: f64,
        fall_max: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let cfg = SimConfig {
            duration,
            dt,
            delay,
            disturbance_std,
            disturbance_tau,
            seed,
            fall_min,
            fall_max,
            integrator: self.options,
        };
        match &self.model {
            Any::Single(m) => simulate_with(py, m, controller, &y0, &cfg),
            Any::Pair(m) => simulate_with(py, m, controller, &y0, &cfg),
        }
    }

    fn __repr__(&self) -> String {
        format!("Model({:?})", self.config.variant.name())
    }
}

fn parse_branch(branch: &str) -> PyResult<Branch> {
    Branch::by_name(branch).ok_or_else(|| {
        PyValueError::new_err(format!(
            "branch = {branch:?} is not one of \"activation\", \"deactivation\", \"auto\""
        ))
    })
}
