"""The independent NumPy model (explicit RK4 at 1 ms, ``baselines/numpy_model.py``) agrees with the
Rust core: derivatives, the equilibrium, an excitation step and the task's episodes."""

from baselines.numpy_model import validate


def test_numpy_model_agrees_with_the_rust_core():
    res = validate(verbose=False)
    assert res["derivative_rel_err"] < 1e-8
    assert res["equilibrium_dtheta"] < 1e-4
    assert res["step_err_sdirk3_10ms"] < 1e-3
    assert res["task_same_end"] == 1.0 and res["task_flags_equal"] == 1.0
    assert res["task_reward_err"] < 1e-4
    assert res["ok"] == 1.0
