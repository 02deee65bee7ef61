"""Experiment harness run from the checkout: evaluation protocol, SB3 training and the
learned-vs-model-based benchmark (``python -m baselines.compare``)."""
