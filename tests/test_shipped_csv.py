"""Every CSV the repository ships reads as a table: each line has its header's field count, and
``pandas.read_csv`` reads it (a ForwardSway row with two more fields than the header, as the
study's ``episodes.csv`` once had, fails both). Leading ``#`` lines are comments (the thesis
tables in ``swaygym/data``)."""

from __future__ import annotations

import csv
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def shipped_csvs() -> list[Path]:
    """The CSVs tracked by git and the package's data files (these also without git)."""
    paths = set((ROOT / "envs" / "swaygym" / "data").glob("*.csv"))
    try:
        listed = subprocess.run(
            ["git", "ls-files", "*.csv"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        listed = []
    paths |= {ROOT / p for p in listed}
    return sorted(p for p in paths if p.is_file())


def _comment_lines(path: Path) -> int:
    with open(path, newline="") as fh:
        n = 0
        for line in fh:
            if not line.startswith("#"):
                break
            n += 1
    return n


CSVS = shipped_csvs()


def test_the_data_files_are_found():
    names = {p.relative_to(ROOT).as_posix() for p in CSVS}
    assert "envs/swaygym/data/benchmark_v1_baselines.csv" in names


def test_every_line_has_the_header_field_count():
    bad = []
    for path in CSVS:
        with open(path, newline="") as fh:
            for _ in range(_comment_lines(path)):
                next(fh)
            rows = csv.reader(fh)
            width = len(next(rows))
            bad += [
                f"{path.relative_to(ROOT)}:{rows.line_num} has {len(r)} fields, header {width}"
                for r in rows
                if len(r) != width
            ]
    assert not bad, "\n".join(bad[:20])


def test_pandas_reads_every_csv():
    pd = pytest.importorskip("pandas")
    for path in CSVS:
        frame = pd.read_csv(path, skiprows=_comment_lines(path), low_memory=False)
        assert len(frame.columns) > 0, path


def test_the_study_writer_takes_the_union_of_the_rows_keys(tmp_path):
    from baselines.multiseed import write_csv

    rows = [
        {"task": "QuietStanding", "fall": False, "score": 0.5},
        {"task": "ForwardSway", "fall": True, "score": 0.25, "settling_time_s": float("nan")},
    ]
    write_csv(tmp_path / "episodes.csv", rows)
    assert (tmp_path / "episodes.csv").read_text().splitlines() == [
        "task,fall,score,settling_time_s",
        "QuietStanding,False,0.5,",
        "ForwardSway,True,0.25,nan",
    ]


def test_the_recoverable_flags_are_those_of_the_region_module():
    # docs/benchmark/recoverable_v1.csv, behind "22 of the 100 PushRecovery starts cannot be
    # recovered": full excitation from the first step, each test seed with its own disturbance
    import numpy as np
    from swaygym.benchmark import protocol
    from swaygym.benchmark.region import impossible_starts

    with open(ROOT / "docs" / "benchmark" / "recoverable_v1.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["seed"]) for r in rows] == list(protocol.TEST_SEEDS)
    shipped = np.array([r["recoverable"] == "1" for r in rows])
    assert np.array_equal(shipped, impossible_starts(protocol.TEST_SEEDS) == 0.0)
    assert int((~shipped).sum()) == 22
