"""Shared helpers for the swaygym model-core tests.

The thesis tables (the thesis: G. A. Mohammed, *Modelling, Analysis and Feedback Control Design
for Upright Standing Sways*, PhD thesis, University of Hull, 2017) are read from the package's
``swaygym/data`` (copies of the thesis's tables: Tables 5.1, 5.2, App. C): plain CSV files whose
lines starting with ``#`` are comments. Every reference value the tests compare against comes
from these tables, from the thesis text, or from an independent computation (scipy, numpy).
"""

import csv
from pathlib import Path

import numpy as np
import pytest
import swaygym

DATA_DIR = Path(swaygym.__file__).parent / "data"


def read_table(name):
    """Rows of ``swaygym/data/<name>`` as dicts; numeric cells become floats, empty cells None."""
    with open(DATA_DIR / name, newline="") as fh:
        lines = [line for line in fh if line.strip() and not line.lstrip().startswith("#")]
    rows = []
    for row in csv.DictReader(lines):
        parsed = {}
        for key, value in row.items():
            value = value.strip()
            if value == "":
                parsed[key] = None
                continue
            try:
                parsed[key] = float(value)
            except ValueError:
                parsed[key] = value
        rows.append(parsed)
    return rows


@pytest.fixture(scope="session")
def table_5_1():
    """Thesis Table 5.1 (SOL-only equilibria), keyed by activation."""
    return {row["activation"]: row for row in read_table("table_5_1_sol_equilibria.csv")}


@pytest.fixture(scope="session")
def table_5_1_mg_max():
    """Thesis §5.1.3: the MG-only system at activation 1."""
    (row,) = read_table("table_5_1_mg_only_max.csv")
    return row


@pytest.fixture(scope="session")
def table_5_2():
    """Thesis Table 5.2 (MG+SOL equilibria with equal relative fibre length), keyed by row."""
    return {int(row["row"]): row for row in read_table("table_5_2_two_muscle_equilibria.csv")}


@pytest.fixture(scope="session")
def sol():
    return swaygym.Model("SOL")


@pytest.fixture(scope="session")
def mg_sol():
    return swaygym.Model("MG+SOL")


def lqr_gain(model, eq, branch="activation"):
    """(A, B, K) at equilibrium ``eq`` with K = swaygym.lqr(A, B, I, I)."""
    a_mat, b_mat = model.linearize(eq.state, eq.excitation, branch=branch)
    n, m = b_mat.shape
    return a_mat, b_mat, swaygym.lqr(a_mat, b_mat, np.eye(n), np.eye(m))


def max_real_part(matrix):
    return float(np.max(np.linalg.eigvals(matrix).real))


def saved_state(path):
    """The parameters and optimizer states (state dicts and torch variables) of an SB3
    ``model.zip``: what must be bit-identical between two runs that trained the same model."""
    from stable_baselines3.common.save_util import load_from_zip_file

    _, params, variables = load_from_zip_file(path, device="cpu")
    return {"params": params, "variables": variables}


def bit_identical(a, b) -> bool:
    """Whether two nested dicts / lists of tensors and plain values are equal bit for bit
    (tensors of the same dtype, ``torch.equal``)."""
    import torch

    if isinstance(a, dict):
        return a.keys() == b.keys() and all(bit_identical(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(bit_identical(x, y) for x, y in zip(a, b, strict=True))
    if torch.is_tensor(a):
        return a.dtype == b.dtype and torch.equal(a, b)
    return a == b
