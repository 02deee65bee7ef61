"""swaygym.options: the envs' keywords declared once, with the core's defaults, and the task facts.

The expected values are written out here from the thesis and docs/environments.md, not read back
from the module.
"""

import inspect
from pathlib import Path

import numpy as np
import pytest
import swaygym
from gymnasium.vector import AutoresetMode
from swaygym import options
from swaygym._core import batch_defaults
from swaygym.sb3 import SwayVecEnv


def test_env_options_defaults_are_the_cores():
    core = batch_defaults()
    opts = options.EnvOptions()
    for name in ("dt", "max_steps", "obs_delay", "obs_noise", "disturbance_std", "symmetric"):
        assert getattr(opts, name) == core[name] and type(getattr(opts, name)) is type(core[name])
    assert (opts.render_mode, opts.reference_frame, dict(opts.extra)) == (None, False, {})


def test_every_env_constructor_shows_the_same_keywords():
    names = [f for f in options.EnvOptions.__dataclass_fields__ if f != "extra"]
    for cls in (swaygym.SwayEnv, swaygym.QuietStandingEnv, swaygym.SwayVectorEnv, SwayVecEnv):
        params = inspect.signature(cls.__init__).parameters
        assert all(params[n].kind is inspect.Parameter.KEYWORD_ONLY for n in names), cls
        assert list(params)[-1] == "batch_kwargs"
    vector = inspect.signature(swaygym.SwayVectorEnv.__init__).parameters
    assert vector["autoreset_mode"].default is AutoresetMode.NEXT_STEP


def test_unknown_keywords_go_to_the_batch_which_names_them():
    opts = options.EnvOptions.of({"dt": 0.02, "method": "rodas3"})
    assert opts.dt == 0.02 and opts.batch_kwargs()["method"] == "rodas3"
    with pytest.raises(TypeError, match="no_such_keyword"):
        swaygym.SwayEnv(no_such_keyword=1)
    with pytest.raises(ValueError, match="render_mode = 'window'"):
        options.EnvOptions(render_mode="window")


def test_fall_band_is_the_documented_one():
    # −2° (no dorsiflexor, thesis §5.1) rounded to −0.035 rad; ≈ 15° (Robinovitch et al. 2002)
    # rounded to 0.26 rad (docs/environments.md)
    low, high = options.FALL_BAND
    assert (low, high) == (-0.035, 0.26)
    assert np.rad2deg(low) == pytest.approx(-2.0, abs=0.01)
    assert np.rad2deg(high) == pytest.approx(14.9, abs=0.1)


def test_batch_seed_reads_ints_and_consecutive_lists():
    assert options.batch_seed(7, 3) == 7
    assert options.batch_seed([7, 8, 9], 3) == 7
    assert options.batch_seed([None, None], 2) is None
    assert options.batch_seed([5, 0, 7], 3, mask=np.array([True, False, True])) == 5
    with pytest.raises(ValueError, match="consecutive"):
        options.batch_seed([1, 3], 2)
    with pytest.raises(ValueError, match="num_envs=3"):
        options.batch_seed([1, 2], 3)
    with pytest.raises(TypeError):
        options.batch_seed(True, 1)


def test_reward_weights_and_score_range_are_the_documented_ones_and_the_batchs():
    # docs/environments.md: upright 1, sway −0.5 (1 − exp(...)), effort −0.2 mean u²
    assert options.REWARD_WEIGHTS == {"upright": 1.0, "sway": 0.5, "effort": 0.2}
    assert options.SCORE_RANGE == (-0.7, 1.0)
    batch = swaygym.Batch("QuietStanding", 1, num_threads=1)
    batch.reset(seed=0)
    u = np.array([[0.3, 0.6]])
    _, reward, _, _, info = batch.step(u)
    w = options.REWARD_WEIGHTS
    assert info["reward_effort"][0] == pytest.approx(-w["effort"] * np.mean(u**2), rel=1e-12)
    assert info["reward_upright"][0] == w["upright"]
    assert options.SCORE_RANGE[0] <= reward[0] <= options.SCORE_RANGE[1]


def test_pytest_ignores_exactly_the_version_notice_that_options_declares():
    # pyproject.toml's filterwarnings repeats swaygym.options.VERSION_NOTICE (TOML cannot import
    # it); read as text, since tomllib is Python >= 3.11 and the package supports 3.10
    pyproject = (Path(__file__).parents[1] / "pyproject.toml").read_text()
    (line,) = [ln for ln in pyproject.splitlines() if ln.startswith("filterwarnings = ")]
    assert f"'ignore:{options.VERSION_NOTICE}:DeprecationWarning'" in line
