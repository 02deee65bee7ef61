"""``python -m baselines.numpy_model``: the NumPy model against the Rust core
(:func:`baselines.numpy_model.validate`); exits 1 where they disagree."""

from baselines.numpy_model import validate


def main() -> int:
    r = validate()
    return 0 if r["ok"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
