//! `swaygym._core.force_length`, `force_length_optimum`, `force_length_params`: the curves of
//! `crate::muscle`, vectorised over lengths, for `swaygym.force_length`'s fits.

use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};

use super::arrays::{self, In};
use crate::muscle::{ForceLength, NAMES};

type Arr<'py> = Bound<'py, PyArray1<f64>>;

/// The curve `name` with thesis parameters `params` (not normalised), or the normalised default
/// curve of the muscle when `params` is None.
fn curve(name: &str, params: Option<Vec<f64>>) -> PyResult<ForceLength> {
    match params {
        None => ForceLength::parse(name),
        Some(p) => ForceLength::from_params(name, &p),
    }
    .map_err(PyValueError::new_err)
}

fn params_vec(params: Option<In<'_>>) -> PyResult<Option<Vec<f64>>> {
    params.map(|p| arrays::vec1("params", &p)).transpose()
}

/// Value f and slope df/dl of curve `name` at each length of `l` (1-D). With `params` (the
/// thesis's own, in its units) the raw curve; without, the normalised one the muscle uses.
#[pyfunction]
#[pyo3(signature = (name, l, params=None))]
pub fn force_length<'py>(
    py: Python<'py>,
    name: &str,
    l: In<'py>,
    params: Option<In<'py>>,
) -> PyResult<(Arr<'py>, Arr<'py>)> {
    let c = curve(name, params_vec(params)?)?;
    let l = arrays::vec1("l", &l)?;
    let (f, df): (Vec<f64>, Vec<f64>) = l.iter().map(|&x| c.eval(x)).unzip();
    Ok((f.into_pyarray(py), df.into_pyarray(py)))
}

/// (l_m, f_m): the optimal length and force of curve `name` (as for `force_length`).
#[pyfunction]
#[pyo3(signature = (name, params=None))]
pub fn force_length_optimum(name: &str, params: Option<In<'_>>) -> PyResult<(f64, f64)> {
    Ok(curve(name, params_vec(params)?)?.optimum())
}

/// The thesis's fitted parameters of curve `name` on its simulated data (§A.2).
#[pyfunction]
pub fn force_length_params(name: &str) -> PyResult<Vec<f64>> {
    ForceLength::thesis_params(name)
        .map(<[f64]>::to_vec)
        .ok_or_else(|| PyValueError::new_err(crate::muscle::unknown_name(name)))
}

/// The curve names, in the order of chapter 3.
#[pyfunction]
pub fn force_length_names() -> Vec<&'static str> {
    NAMES.to_vec()
}

/// The `force_length` keyword of `Model` and `Batch`: one name for both muscles, or an
/// `(mg, sol)` pair.
pub fn names(value: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(vec![s.to_str()?.to_string()]);
    }
    let bad = || {
        PyValueError::new_err(format!(
            "force_length = {} must be a name or an (mg, sol) pair of names, one of {}",
            value.repr().map(|r| r.to_string()).unwrap_or_default(),
            NAMES.map(|n| format!("{n:?}")).join(", ")
        ))
    };
    let items: Vec<String> = value.extract().map_err(|_| bad())?;
    if items.len() != 2 {
        return Err(bad());
    }
    Ok(items)
}

/// The `force_length` a model reports: its name, or the `(mg, sol)` pair where they differ.
pub fn report<'py>(
    py: Python<'py>,
    config: &crate::model::ModelConfig,
) -> PyResult<Bound<'py, PyAny>> {
    let muscles = config.variant.muscles();
    let names: Vec<&str> = muscles
        .iter()
        .map(|m| config.force_length(m).name())
        .collect();
    if names.iter().all(|n| *n == names[0]) {
        Ok(PyString::new(py, names[0]).into_any())
    } else {
        Ok(PyTuple::new(py, names)?.into_any())
    }
}
