//! Array conversion between NumPy and nalgebra, with the shape and finiteness checks that make
//! bad input a clear `ValueError`.

use nalgebra::{DMatrix, SMatrix, SVector};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, ToPyArray};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pub fn check_finite<'a>(name: &str, values: impl Iterator<Item = &'a f64>) -> PyResult<()> {
    for (i, v) in values.enumerate() {
        if !v.is_finite() {
            return Err(PyValueError::new_err(format!("{name}[{i}] = {v} is not finite")));
        }
    }
    Ok(())
}

/// A length-N vector from a 1-D array, checked for shape and finiteness.
pub fn svector<const N: usize>(name: &str, a: &PyReadonlyArray1<'_, f64>) -> PyResult<SVector<f64, N>> {
    let v = a.as_array();
    if v.len() != N {
        return Err(PyValueError::new_err(format!(
            "{name} has shape ({},), expected ({N},)",
            v.len()
        )));
    }
    check_finite(name, v.iter())?;
    Ok(SVector::<f64, N>::from_iterator(v.iter().copied()))
}

pub fn dmatrix(a: &PyReadonlyArray2<'_, f64>) -> DMatrix<f64> {
    let v = a.as_array();
    DMatrix::from_fn(v.shape()[0], v.shape()[1], |i, j| v[[i, j]])
}

pub fn from_dmatrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    numpy::ndarray::Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).to_pyarray(py)
}

pub fn from_smatrix<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &SMatrix<f64, R, C>,
) -> Bound<'py, PyArray2<f64>> {
    numpy::ndarray::Array2::from_shape_fn((R, C), |(i, j)| m[(i, j)]).to_pyarray(py)
}

pub fn from_svector<'py, const N: usize>(py: Python<'py>, v: &SVector<f64, N>) -> Bound<'py, PyArray1<f64>> {
    v.as_slice().to_pyarray(py)
}

/// Rows of fixed-size vectors as a (T, N) array, moved without a copy.
pub fn rows<'py, const N: usize>(py: Python<'py>, rows: &[SVector<f64, N>]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = rows.iter().flat_map(|r| r.iter().copied()).collect();
    let arr = numpy::ndarray::Array2::from_shape_vec((rows.len(), N), flat).expect("shape");
    numpy::IntoPyArray::into_pyarray(arr, py)
}
