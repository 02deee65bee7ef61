//! Array conversion between NumPy and nalgebra, with the shape and finiteness checks that make
//! bad input a clear `ValueError`.

use nalgebra::{DMatrix, SMatrix, SVector};
use numpy::{
    AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn, PyUntypedArrayMethods, ToPyArray,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Any array-like input, converted to float64 by NumPy; shapes are checked here so that a wrong
/// one is a `ValueError` that names the argument.
pub type In<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;
/// A 2-D float64 array returned to Python.
pub type Mat<'py> = Bound<'py, PyArray2<f64>>;

pub fn check_finite<'a>(name: &str, values: impl Iterator<Item = &'a f64>) -> PyResult<()> {
    for (i, v) in values.enumerate() {
        if !v.is_finite() {
            return Err(PyValueError::new_err(format!(
                "{name}[{i}] = {v} is not finite"
            )));
        }
    }
    Ok(())
}

fn check_ndim(name: &str, a: &In<'_>, ndim: usize, expected: &str) -> PyResult<()> {
    if a.ndim() != ndim {
        return Err(PyValueError::new_err(format!(
            "{name} has shape {:?}, expected {expected}",
            a.shape()
        )));
    }
    Ok(())
}

/// The values of a 1-D array, checked for finiteness.
pub fn vec1(name: &str, a: &In<'_>) -> PyResult<Vec<f64>> {
    check_ndim(name, a, 1, "a 1-D array")?;
    let v: Vec<f64> = a.as_array().iter().copied().collect();
    check_finite(name, v.iter())?;
    Ok(v)
}

/// A length-N vector from a 1-D array, checked for shape and finiteness.
pub fn svector<const N: usize>(name: &str, a: &In<'_>) -> PyResult<SVector<f64, N>> {
    let v: SVector<f64, N> = svector_unchecked(name, a)?;
    check_finite(name, v.iter())?;
    Ok(v)
}

/// A length-N vector from a 1-D array, checked for shape only (NaN and infinities pass).
pub fn svector_unchecked<const N: usize>(name: &str, a: &In<'_>) -> PyResult<SVector<f64, N>> {
    check_ndim(name, a, 1, &format!("({N},)"))?;
    let v = a.as_array();
    if v.len() != N {
        return Err(PyValueError::new_err(format!(
            "{name} has shape ({},), expected ({N},)",
            v.len()
        )));
    }
    Ok(SVector::<f64, N>::from_iterator(v.iter().copied()))
}

/// A matrix from a 2-D array, checked for finiteness.
pub fn dmatrix(name: &str, a: &In<'_>) -> PyResult<DMatrix<f64>> {
    check_ndim(name, a, 2, "a 2-D array")?;
    let v = a.as_array();
    check_finite(name, v.iter())?;
    Ok(DMatrix::from_fn(v.shape()[0], v.shape()[1], |i, j| {
        v[[i, j]]
    }))
}

pub fn from_dmatrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Mat<'py> {
    numpy::ndarray::Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).to_pyarray(py)
}

pub fn from_smatrix<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &SMatrix<f64, R, C>,
) -> Mat<'py> {
    numpy::ndarray::Array2::from_shape_fn((R, C), |(i, j)| m[(i, j)]).to_pyarray(py)
}

pub fn from_svector<'py, const N: usize>(
    py: Python<'py>,
    v: &SVector<f64, N>,
) -> Bound<'py, PyArray1<f64>> {
    v.as_slice().to_pyarray(py)
}

/// Rows of fixed-size vectors as a (T, N) array, moved without a copy.
pub fn rows<'py, const N: usize>(py: Python<'py>, rows: &[SVector<f64, N>]) -> Mat<'py> {
    let flat: Vec<f64> = rows.iter().flat_map(|r| r.iter().copied()).collect();
    let arr = numpy::ndarray::Array2::from_shape_vec((rows.len(), N), flat).expect("shape");
    numpy::IntoPyArray::into_pyarray(arr, py)
}
