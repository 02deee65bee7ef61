"""SwayGym's benchmark protocol v1: held-out test seeds, normalised scores, crossed-design
statistics, the intermittency criterion, and a score card for anyone's agent.

- :mod:`swaygym.benchmark.stats`: the one bootstrap engine (training seeds × evaluation seeds,
  crossed), paired comparisons against a baseline, Wilson, rliable-style aggregates;
- :mod:`swaygym.benchmark.intermittency`: whether an MG is controlled intermittently, measured
  against chance (Cohen's κ) and against the better constant law.

Statistics and criteria are pure functions over arrays; nothing here reads or writes files except
the command line (``python -m swaygym.benchmark``), which nothing imports.
"""
