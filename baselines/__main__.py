"""``python -m baselines`` runs the benchmark, ``python -m baselines.compare`` (a command, which
no module imports: it is run as ``__main__``)."""

import runpy

runpy.run_module("baselines.compare", run_name="__main__", alter_sys=True)
