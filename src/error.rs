//! Errors of the model core. The bindings turn every variant into a Python `ValueError`.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    /// A parameter is missing, non-finite or out of its admissible range.
    Parameter(String),
    /// An input array has the wrong shape or holds a non-finite or out-of-range value.
    Input(String),
    /// A nonlinear solve (tuning, equilibrium, fibre balance) found no solution.
    NoSolution(String),
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::Parameter(m) | ModelError::Input(m) | ModelError::NoSolution(m) => {
                f.write_str(m)
            }
        }
    }
}

impl std::error::Error for ModelError {}
