//! `Batch.expert_step` and `expert_defaults`: the expert's planning (`env::expert`) over a batch.
//! The arrays are checked and flattened here; the planning runs on the batch's pool with the GIL
//! released.

use numpy::PyUntypedArrayMethods;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::arrays::{check_finite, In};
use crate::env::{Batch, ExpertSettings, Feedback, Plan, DEFAULT_EXPERT, MAX_KNOTS};
use crate::model::{Model, ModelSize};

/// The per-env feedback laws and warm plans of one call, flat and row-major: x_e (n × N),
/// u_e (n × M), K (n × M × N), plan (n × knots × M).
pub(super) struct ExpertInputs {
    pub x_e: Vec<f64>,
    pub u_e: Vec<f64>,
    pub k: Vec<f64>,
    pub plan: Vec<f64>,
}

/// What one call gives: excitations (n × M), plans (n × knots × M) and predicted returns (n).
pub(super) struct ExpertOutputs {
    pub excitation: Vec<f64>,
    pub plan: Vec<f64>,
    pub value: Vec<f64>,
}

fn flat(name: &str, a: &In<'_>, shape: &[usize]) -> PyResult<Vec<f64>> {
    if a.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "{name} has shape {:?}, expected {shape:?}",
            a.shape()
        )));
    }
    let v: Vec<f64> = a.as_array().iter().copied().collect();
    check_finite(name, v.iter())?;
    Ok(v)
}

/// Check every array's shape (n envs, m muscles, s states, `knots`) and finiteness.
pub(super) fn inputs(
    arrays: [&In<'_>; 4],
    n: usize,
    m: usize,
    s: usize,
    knots: usize,
) -> PyResult<ExpertInputs> {
    let [x_e, u_e, k, plan] = arrays;
    Ok(ExpertInputs {
        x_e: flat("x_e", x_e, &[n, s])?,
        u_e: flat("u_e", u_e, &[n, m])?,
        k: flat("k", k, &[n, m, s])?,
        plan: flat("plan", plan, &[n, knots, m])?,
    })
}

/// Plan every env of `b` (`Env::expert_step`) on its pool.
pub(super) fn expert_step<const M: usize, const N: usize>(
    b: &mut Batch<M, N>,
    inp: &ExpertInputs,
    s: &ExpertSettings,
) -> ExpertOutputs
where
    Model<M, N>: ModelSize<M, N>,
{
    let cfg = b.config().clone();
    let knots = s.knots;
    let steps = b.map_envs(|i, env| {
        let fb = Feedback::<M, N> {
            x_e: nalgebra::SVector::from_column_slice(&inp.x_e[i * N..(i + 1) * N]),
            u_e: nalgebra::SVector::from_column_slice(&inp.u_e[i * M..(i + 1) * M]),
            k: nalgebra::SMatrix::from_row_slice(&inp.k[i * M * N..(i + 1) * M * N]),
        };
        let mut warm: Plan<M> = [[0.0; M]; MAX_KNOTS];
        let row = &inp.plan[i * knots * M..(i + 1) * knots * M];
        for (j, knot) in warm.iter_mut().enumerate().take(knots) {
            knot.copy_from_slice(&row[j * M..(j + 1) * M]);
        }
        env.expert_step(&cfg, &fb, &warm, s)
    });
    let mut out = ExpertOutputs {
        excitation: Vec::with_capacity(steps.len() * M),
        plan: Vec::with_capacity(steps.len() * knots * M),
        value: Vec::with_capacity(steps.len()),
    };
    for st in &steps {
        out.excitation.extend_from_slice(&st.excitation);
        st.plan[..knots]
            .iter()
            .for_each(|k| out.plan.extend_from_slice(k));
        out.value.push(st.value);
    }
    out
}

/// The planner's settings from the keywords, checked by the core.
#[allow(clippy::too_many_arguments)]
pub(super) fn settings(
    knot_steps: i64,
    knots: i64,
    tail_steps: i64,
    samples: i64,
    iterations: i64,
    elites: i64,
    sigma: f64,
    clairvoyant: bool,
) -> PyResult<ExpertSettings> {
    let count = |name: &str, v: i64| -> PyResult<usize> {
        usize::try_from(v).map_err(|_| PyValueError::new_err(format!("{name} = {v} must be >= 0")))
    };
    let s = ExpertSettings {
        knot_steps: count("knot_steps", knot_steps)?,
        knots: count("knots", knots)?,
        tail_steps: count("tail_steps", tail_steps)?,
        samples: count("samples", samples)?,
        iterations: count("iterations", iterations)?,
        elites: count("elites", elites)?,
        sigma,
        clairvoyant,
    };
    s.validate().map_err(super::to_py)?;
    Ok(s)
}

/// The expert's default settings (`env::DEFAULT_EXPERT`), and the most knots a plan may have.
#[pyfunction]
pub fn expert_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let s = DEFAULT_EXPERT;
    let d = PyDict::new(py);
    d.set_item("knot_steps", s.knot_steps)?;
    d.set_item("knots", s.knots)?;
    d.set_item("tail_steps", s.tail_steps)?;
    d.set_item("samples", s.samples)?;
    d.set_item("iterations", s.iterations)?;
    d.set_item("elites", s.elites)?;
    d.set_item("sigma", s.sigma)?;
    d.set_item("clairvoyant", s.clairvoyant)?;
    d.set_item("max_knots", MAX_KNOTS)?;
    Ok(d)
}
