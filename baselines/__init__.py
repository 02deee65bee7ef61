"""Experiment harness (filled by a later issue)."""
