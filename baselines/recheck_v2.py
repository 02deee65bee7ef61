"""Recheck protocol v2's published figures on seeds that nothing has seen (60 000-60 099).

    python -m baselines.recheck_v2 [--checkout .]

For a few settings it reruns LQR and the expert, and a committed learned arm, on the unseen
seeds, normalised with the shipped references, and prints beside each published figure (the
shipped ``benchmark_v2_baselines.csv``) the same figure on the unseen seeds: the expert's paired
margin over LQR, the arm's normalised score and its share of the LQR-to-expert gap. This module
is a leaf: nothing imports it.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from swaygym.benchmark import protocol, references, stats, suite
from swaygym.benchmark.scorecard import load_agent

#: Seeds no result of the project has used (disjoint from every declared set).
UNSEEN = range(60_000, 60_100)
#: The settings rechecked, and the learned arm of each.
CHECKS = (
    ("QuietStanding/0ms", "ppo"),
    ("ForwardSway/0ms", "ppo"),
    ("PushRecovery-v1/0ms", "ppo"),
    ("PushRecovery-v1/cohort", "ppo@v0"),
    ("QuietStanding/sensory", "rppo"),
)


def _iv(row: dict, key: str) -> str:
    lo, hi = float(row[key + "_low"]), float(row[key + "_high"])
    return f"{float(row[key]):+.4f} [{lo:+.4f}, {hi:+.4f}]"


def main(argv: list[str] | None = None) -> int:
    """Print the recheck; returns the exit status."""
    p = argparse.ArgumentParser(
        prog="python -m baselines.recheck_v2", description=__doc__.split("\n")[0]
    )
    p.add_argument("--checkout", default=".", help="where the committed models lie")
    args = p.parse_args(argv)
    published = {(r["setting"], r["arm"]): r for r in references.shipped_rows()}
    for name, arm in CHECKS:
        s, t0 = protocol.setting(name), time.perf_counter()
        base = suite.baselines(s)
        norm = {
            a: np.asarray(protocol.normalise_v2(suite.evaluate_setting(
                base[a][0], s, UNSEEN, on_state=base[a][1], num_threads=2 if a == "expert" else 1,
            ).episodes["score"], name))[None]
            for a in ("lqr", "expert")
        }  # fmt: skip
        m = stats.paired_difference(norm["expert"], norm["lqr"])
        print(f"{name}: expert − LQR {m.point:+.4f} [{m.low:+.4f}, {m.high:+.4f}] on the unseen "
              f"seeds; published {_iv(published[(name, 'expert')], 'vs_lqr')}")  # fmt: skip
        paths = references.learned_agents(s, args.checkout).get(arm, [])
        runs = [suite.evaluate_setting(load_agent(str(q), s.task), s, UNSEEN) for q in paths]
        if runs:
            x = np.stack(
                [np.asarray(protocol.normalise_v2(r.episodes["score"], name)) for r in runs]
            )
            iv, g = stats.crossed_bootstrap(x), stats.gap_closed(x, norm["lqr"], norm["expert"])
            row = published[(name, arm)]
            print(f"  {arm}: normalised {iv.point:.4f} [{iv.low:.4f}, {iv.high:.4f}], published "
                  f"{_iv(row, 'normalised')}; gap closed {g.point:+.2f} [{g.low:+.2f}, "
                  f"{g.high:+.2f}], published {_iv(row, 'gap_closed')}")  # fmt: skip
        print(f"  ({time.perf_counter() - t0:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
