"""pytest's collection settings for the whole checkout (the tests' fixtures are in tests/)."""

# The doctests are collected from every module of envs/swaygym and baselines; the two RLlib
# modules import ray.rllib, which only the RLlib environment has (.ci/rllib, `pip install
# ".[rllib]"`): elsewhere they are left out rather than failing to import.
collect_ignore: list[str] = []
try:
    import ray.rllib  # noqa: F401
except ImportError:
    collect_ignore += ["envs/swaygym/rllib.py", "baselines/rllib.py"]
