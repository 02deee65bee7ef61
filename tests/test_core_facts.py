"""Defaults and task facts are declared once, in the Rust core; every other place that writes one
down is held to the core here.

The core declares the ``Batch`` defaults (``src/batch.rs``, ``src/integrator.rs``; read through
``swaygym._core.batch_defaults()``) and the task facts (``src/task.rs``; ``task_facts()``). The
documented Python signatures (``SwayEnv`` and its task classes, ``SwayVectorEnv``,
``SwayVecEnv``) keep literal defaults for their readers, the stub ``_core.pyi`` and the
extension's own text signatures spell them out too, and the Python constants ``TASKS`` and
``TASK_REFERENCE`` and the harness's target tasks are derived from the core. A drift in any of
them fails a test below; each checker is also shown to catch a doctored copy.
"""

import ast
import inspect
import math
from pathlib import Path

import pytest
import swaygym
import swaygym.controllers as controllers
import swaygym.envs as envs
from gymnasium.vector import AutoresetMode
from swaygym._core import Batch, Model, batch_defaults, expert_defaults, task_facts
from swaygym.sb3 import SwayVecEnv
from swaygym.vector import SwayVectorEnv, parse_autoreset_mode

CORE = batch_defaults()
FACTS = task_facts()
STUB = Path(swaygym.__file__).parent / "_core.pyi"


def drift(defaults, core=CORE):
    """``name = value`` for each default of ``defaults`` that differs from the core's (same type
    and value; ``autoreset_mode`` is compared as an :class:`AutoresetMode`). Keywords the core
    does not declare (``task``, ``render_mode``, ``info_keys``) are not compared."""
    out = []
    for name, value in defaults.items():
        if name == "autoreset_mode":
            if parse_autoreset_mode(value) is not parse_autoreset_mode(core["autoreset"]):
                out.append(f"{name} = {value!r}, core autoreset = {core['autoreset']!r}")
        elif name in core and (type(value) is not type(core[name]) or value != core[name]):
            out.append(f"{name} = {value!r}, core {core[name]!r}")
    return out


def signature_defaults(func):
    """The defaults of ``func``'s keywords, as :func:`inspect.signature` reads them."""
    params = inspect.signature(func).parameters.values()
    return {p.name: p.default for p in params if p.default is not inspect.Parameter.empty}


def stub_defaults(class_name):
    """The defaults of ``class_name``'s ``__new__`` or ``__init__`` in ``_core.pyi`` (parsed, not
    imported); a default that is not a literal (``...``) is reported as such."""
    tree = ast.parse(STUB.read_text())
    (cls,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == class_name]
    funcs = [f for f in cls.body if isinstance(f, ast.FunctionDef)]
    (init,) = [f for f in funcs if f.name in ("__new__", "__init__")]
    args = init.args
    positional = args.args[len(args.args) - len(args.defaults) :]
    named = list(zip(positional, args.defaults, strict=True))
    named += [(a, d) for a, d in zip(args.kwonlyargs, args.kw_defaults, strict=True) if d]
    out = {}
    for arg, default in named:
        value = ast.literal_eval(default)
        out[arg.arg] = "<no literal default>" if value is Ellipsis else value
    return out


# --- the checkers catch a drift -------------------------------------------------------------


def test_drift_checker_catches_a_doctored_default():
    assert drift({"dt": 0.01, "max_steps": 1000, "task": "x"}) == []
    assert drift({"dt": 0.02}) == ["dt = 0.02, core 0.01"]
    assert drift({"max_steps": 1000.0}) == ["max_steps = 1000.0, core 1000"]
    assert drift({"symmetric": 0}) == ["symmetric = 0, core False"]
    assert drift({"autoreset_mode": AutoresetMode.SAME_STEP}) != []


def test_stub_reader_sees_a_doctored_stub(tmp_path, monkeypatch):
    text = STUB.read_text().replace("max_steps: int = 1000", "max_steps: int = 500", 1)
    monkeypatch.setattr(f"{__name__}.STUB", tmp_path / "_core.pyi")
    (tmp_path / "_core.pyi").write_text(text)
    assert "max_steps = 500, core 1000" in drift(stub_defaults("Batch"))


# --- the defaults -------------------------------------------------------------------------------


def test_core_defaults_are_the_documented_ones():
    # docs/environments.md and the envs' Arguments tables: 10 ms control step, 10 s episodes, no
    # delay or noise, the §7.2.4 disturbance of 0.64 N m, [0, 1] actions, the asymmetric Gaussian
    # of eq. 3.7, SDIRK3 at 10 ms, the state observation (src/env/sensing.rs).
    assert CORE == {
        "num_threads": None,
        "dt": 0.01,
        "max_steps": 1000,
        "obs_delay": 0.0,
        "obs_noise": 0.0,
        "disturbance_std": 0.64,
        "symmetric": False,
        "autoreset": "next_step",
        "randomize": None,
        "recoverable_starts": False,
        "params": None,
        "force_length": "asymmetric_gaussian",
        "method": "sdirk3",
        "max_step": 0.01,
        "observation": "state",
        "sensors": None,
        "lanes": False,
    }
    assert swaygym.DEFAULT_DISTURBANCE_STD == CORE["disturbance_std"]


ENV_CLASSES = [envs.SwayEnv, *envs._TASK_CLASSES.values(), SwayVectorEnv, SwayVecEnv]


@pytest.mark.parametrize("cls", ENV_CLASSES, ids=lambda c: c.__name__)
def test_python_signature_defaults_are_the_cores(cls):
    defaults = signature_defaults(cls.__init__)
    # every Batch keyword the class takes by name is compared (the rest go through **kwargs)
    assert {"dt", "max_steps", "obs_delay", "obs_noise", "disturbance_std"} <= set(defaults)
    assert drift(defaults) == []


def test_stub_and_extension_signatures_are_the_cores():
    stub, runtime = stub_defaults("Batch"), signature_defaults(Batch)
    assert set(stub) == set(runtime) == set(CORE)
    assert drift(stub) == []
    assert drift(runtime) == []
    for name in ("method", "max_step"):
        assert stub_defaults("Model")[name] == signature_defaults(Model)[name] == CORE[name]


def test_the_experts_signatures_are_the_cores():
    """Batch.expert_step's text signature and its stub spell out the core's DEFAULT_EXPERT."""
    core = {k: v for k, v in expert_defaults().items() if k != "max_knots"}
    runtime = signature_defaults(Batch.expert_step)
    tree = ast.parse(STUB.read_text())
    (cls,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Batch"]
    (func,) = [f for f in cls.body if isinstance(f, ast.FunctionDef) and f.name == "expert_step"]
    stub = {
        a.arg: ast.literal_eval(d)
        for a, d in zip(func.args.kwonlyargs, func.args.kw_defaults, strict=True)
        if d is not None
    }
    assert set(runtime) == set(stub) == set(core)
    assert drift(runtime, core) == [] and drift(stub, core) == []


def test_default_batch_and_model_run_with_the_core_defaults():
    b = Batch("QuietStanding", 2)
    kwargs = {k: v for k, v in b.init_kwargs.items() if k not in ("task", "num_envs")}
    assert kwargs == CORE
    assert (b.dt, b.max_steps, b.autoreset) == (CORE["dt"], CORE["max_steps"], CORE["autoreset"])
    params = Model("MG+SOL").params
    assert (params["method"], params["max_step"]) == (CORE["method"], CORE["max_step"])


# --- the task facts ---------------------------------------------------------------------------


def task_fact_drift(tasks, reference, target_tasks, facts=FACTS):
    """Where the Python-side task constants differ from the core's facts."""
    out = []
    if tuple(tasks) != tuple(facts):
        out.append(f"TASKS = {tuple(tasks)}, core {tuple(facts)}")
    for task, (variant, activation) in reference.items():
        f = facts.get(task, {})
        if (variant, activation) != (f.get("variant"), f.get("reference_activation")):
            out.append(f"TASK_REFERENCE[{task!r}] = {(variant, activation)}")
    if set(reference) != set(facts):
        out.append(f"TASK_REFERENCE covers {sorted(reference)}")
    observing = tuple(t for t, f in facts.items() if f["observes_target"])
    if tuple(target_tasks) != observing:
        out.append(f"target tasks {tuple(target_tasks)}, core {observing}")
    return out


def test_task_fact_checker_catches_a_doctored_fact():
    good = (envs.TASKS, controllers.TASK_REFERENCE, ("ForwardSway",))
    assert task_fact_drift(*good) == []
    doctored = {**controllers.TASK_REFERENCE, "ForwardSway": ("MG+SOL", 0.47)}
    assert task_fact_drift(envs.TASKS, doctored, ("ForwardSway",)) == [
        "TASK_REFERENCE['ForwardSway'] = ('MG+SOL', 0.47)"
    ]
    assert task_fact_drift(envs.TASKS[:3], controllers.TASK_REFERENCE, ("ForwardSway",)) != []
    assert task_fact_drift(envs.TASKS, controllers.TASK_REFERENCE, ()) != []


def test_python_task_constants_are_the_cores():
    from baselines.evaluate import _TARGET_TASKS

    assert task_fact_drift(envs.TASKS, controllers.TASK_REFERENCE, _TARGET_TASKS) == []
    assert set(envs.ENV_IDS) == set(FACTS)


def test_task_facts_are_the_documented_ones():
    # src/task.rs's table, the envs' docstrings and docs/environments.md, written out
    # independently.
    activations = {
        t: (f["variant"], f["reference_activation"], f["start_activation"])
        for t, f in FACTS.items()
    }
    assert activations == {
        "QuietStanding": ("MG+SOL", 0.13, 0.13),
        "QuietStandingSoleus": ("SOL", 0.23, 0.23),
        "ForwardSway": ("MG+SOL", 0.52, 0.13),
        "PushRecovery": ("MG+SOL", 0.13, 0.13),
    }
    state = ["theta", "omega", "l_mg", "l_sol", "a_mg", "a_sol"]
    assert FACTS["ForwardSway"]["obs_names"] == [*state, "theta_target"]
    assert FACTS["QuietStandingSoleus"]["obs_names"] == ["theta", "omega", "l_sol", "a_sol"]
    assert FACTS["QuietStanding"]["muscles"] == ["mg", "sol"]


@pytest.mark.parametrize("task", list(FACTS))
def test_batch_model_and_controllers_follow_the_task_facts(task):
    facts = FACTS[task]
    b = Batch(task, 1)
    assert b.obs_names == facts["obs_names"] and b.muscles == facts["muscles"]
    assert b.obs_dim == len(facts["obs_names"])
    model = Model(facts["variant"])
    assert model.state_names == facts["obs_names"][: len(model.state_names)]
    ctrl = controllers.LQRController.for_task(task)
    assert ctrl.obs_dim == len(facts["obs_names"])
    ref = model.equilibrium(facts["reference_activation"])
    assert math.isclose(b.reference_state()[0, 0], ref.state[0], rel_tol=1e-12)


def _stub_docs():
    import importlib.util

    path = Path(__file__).resolve().parents[1] / ".ci" / "stub_docs.py"
    spec = importlib.util.spec_from_file_location("stub_docs", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_stubs_docstrings_are_the_extensions():
    import swaygym._core as core

    stub_docs = _stub_docs()
    text = STUB.read_text()
    assert stub_docs.drift(core, text) == []
    assert '"""Step every env; returns (obs, reward, terminated, truncated, info).' in text
    doctored = text.replace("from the CARE solved in Rust", "from the CARE solved in C")
    assert stub_docs.drift(core, doctored) == ["lqr"]
    undocumented = text.replace('"""An equilibrium: `state`', '"""An equilibrium: state', 1)
    assert stub_docs.drift(core, undocumented) == ["Equilibrium"]
    assert stub_docs.rewrite(core, doctored) != doctored
    assert stub_docs.drift(core, stub_docs.rewrite(core, doctored)) == []
