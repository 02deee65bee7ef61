"""``python -m swaygym.cohort [--check] [--out DIR]``: regenerate the shipped cohort files (or, with
``--check``, compare them), from their seeds (:mod:`swaygym.cohort`)."""

from __future__ import annotations

import argparse
import sys
from importlib import resources
from pathlib import Path

from swaygym import cohort


def main(argv: list[str] | None = None) -> int:
    """``python -m swaygym.cohort [--check] [--out DIR]``: regenerate the cohort files."""
    ap = argparse.ArgumentParser(
        prog="python -m swaygym.cohort", description=(cohort.__doc__ or "").split("\n")[0]
    )
    ap.add_argument("--check", action="store_true", help="compare with the shipped files")
    ap.add_argument("--out", type=Path, default=None, help="directory (default: swaygym/data)")
    args = ap.parse_args(argv)
    data = Path(str(resources.files("swaygym").joinpath("data")))
    out = data if args.out is None else args.out
    status = 0
    for name in cohort.COHORTS:
        text = cohort.to_csv(cohort.generate(name, progress=sys.stderr.isatty()))
        path = out / cohort.filename(name)
        if args.check:
            same = (data / cohort.filename(name)).read_text() == text
            print(f"{cohort.filename(name)}: {'identical' if same else 'DIFFERS'}")
            status |= not same
        else:
            out.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            print(f"wrote {path}")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
