"""Helpers shared by the environment tests (``tests/test_env_*.py``).

Imported by those files as a plain module (pytest puts ``tests/`` on ``sys.path``); it defines no
fixtures that other test files would pick up.
"""

import math

import numpy as np

TASKS = ("QuietStanding", "QuietStandingSoleus", "ForwardSway", "PushRecovery")
ENV_IDS = tuple(f"swaygym/{task}-v0" for task in TASKS)
#: Number of muscles (action components) per task: only QuietStandingSoleus is SOL-only.
ACT_DIM = {task: 1 if task == "QuietStandingSoleus" else 2 for task in TASKS}
#: Observation length per task (docs/environments.md): the state, plus theta_target for ForwardSway.
OBS_DIM = {
    "QuietStanding": 6,
    "QuietStandingSoleus": 4,
    "ForwardSway": 7,
    "PushRecovery": 6,
}

#: Documented (docs/environments.md, src/task.rs) constants, written out here independently of the
#: code.
FALL_MIN = -0.035
FALL_MAX = 0.26
SWAY_SCALE = math.radians(2.0)
W_SWAY = 0.5
W_EFFORT = 0.2


def sway_reward(theta, theta_ref):
    """r_sway = -0.5 (1 - exp(-((theta - theta_ref) / 2 deg)^2)) (docs/environments.md)."""
    d = (np.asarray(theta, dtype=np.float64) - np.asarray(theta_ref, dtype=np.float64)) / (
        SWAY_SCALE
    )
    return -W_SWAY * (1.0 - np.exp(-(d**2)))


def effort_reward(u):
    """r_effort = -0.2 mean_i u_i^2 over the muscles (README); ``u`` is (n, M)."""
    u = np.asarray(u, dtype=np.float64)
    return -W_EFFORT * np.mean(u**2, axis=-1)


def flatten(outputs, prefix=""):
    """A flat ``{name: array}`` of a reset/step result (tuples and nested info dicts)."""
    flat = {}
    if isinstance(outputs, tuple):
        names = ("obs", "info") if len(outputs) == 2 else ("obs", "rew", "term", "trunc", "info")
        for name, value in zip(names, outputs, strict=True):
            flat.update(flatten(value, prefix + name))
    elif isinstance(outputs, dict):
        for key, value in outputs.items():
            flat.update(flatten(value, f"{prefix}.{key}"))
    else:
        flat[prefix] = np.array(outputs, copy=True)
    return flat


def record(batch, actions, seed):
    """Reset ``batch`` with ``seed`` and step it through ``actions`` (T, n, M): a list of flat
    results, the reset's first."""
    out = [flatten(batch.reset(seed=seed))]
    for a in actions:
        out.append(flatten(batch.step(a)))
    return out


def rows(recording, index):
    """The rows ``index`` (a slice over envs) of every array of a recording."""
    return [{k: v[index] for k, v in step.items()} for step in recording]


def assert_recordings_equal(a, b):
    """Bit-identical recordings: same keys, same dtypes, same values at every step."""
    assert len(a) == len(b)
    for t, (sa, sb) in enumerate(zip(a, b, strict=True)):
        assert sa.keys() == sb.keys(), t
        for key in sa:
            assert sa[key].dtype == sb[key].dtype, (t, key)
            np.testing.assert_array_equal(sa[key], sb[key], err_msg=f"step {t}, {key}")


def all_arrays(obj):
    """Every numeric array inside a (nested) info dict or tuple of outputs."""
    if isinstance(obj, dict):
        for value in obj.values():
            yield from all_arrays(value)
    elif isinstance(obj, (tuple, list)):
        for value in obj:
            yield from all_arrays(value)
    elif isinstance(obj, np.ndarray) and obj.dtype != object:
        yield obj
    elif isinstance(obj, (int, float, np.number)):
        yield np.asarray(obj)
