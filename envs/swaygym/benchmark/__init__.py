"""SwayGym protocols v1 and v2: held-out test seeds, normalised scores, crossed-design
statistics, the intermittency criterion, a ceiling for every setting (v2), and a score card for
anyone's agent (docs/benchmark.md).

- :mod:`swaygym.benchmark.protocol`: the protocols declared once (v1: tasks, delays, episode
  length, fall band, test seeds 10 000-10 099, the normalised score and its shipped references;
  v2: the suite of settings, its test seeds 40 000-40 199 and reference seeds 50 000-50 999);
- :mod:`swaygym.benchmark.suite`: a policy on a v2 setting, the settings' baselines (the expert of
  :mod:`swaygym.expert` among them) and the static bound;
- :mod:`swaygym.benchmark.references`: v2's references on their own seeds, its baseline rows
  and the committed learned agents' rows;
- :mod:`swaygym.benchmark.card`: v2's score card of an agent;
- :mod:`swaygym.benchmark.evaluate`: :func:`~swaygym.benchmark.evaluate.evaluate` runs anything with
  SB3's ``predict`` on the test seeds, all at once, and returns per-episode records;
- :mod:`swaygym.benchmark.stats`: the one bootstrap engine (training seeds × evaluation seeds,
  crossed), paired comparisons against a baseline, Wilson, rliable-style aggregates;
- :mod:`swaygym.benchmark.intermittency`: whether an MG is controlled intermittently, measured
  against chance (Cohen's κ) and against the better constant law, with a ±20% sensitivity table;
- :mod:`swaygym.benchmark.scorecard`: loading and checking an AGENT, the score card's rows;
- :mod:`swaygym.benchmark.region`: PushRecovery's recoverable region and its physical limit;
- :mod:`swaygym.benchmark.cli`: ``python -m swaygym.benchmark score | baselines | region``, each
  with ``--suite v2`` where it applies (a leaf).

The model is that of G. A. Mohammed, *Modelling, Analysis and Feedback Control Design for Upright
Standing Sways*, PhD thesis, University of Hull, 2017.
"""
