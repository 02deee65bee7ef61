"""Virtual cohorts: fixed sets of subjects drawn from the thesis's parameter ranges.

A cohort is a list of subjects, each a set of :class:`swaygym.Model` parameters drawn uniformly
from the ranges of :meth:`swaygym._core.Batch.default_ranges` (App. C's anatomical survey for the
muscles, Zajac's (1989) 2-9% for the tendon strain ε0 at f_m0, Robinovitch et al.'s (2002)
subjects for mass and stature), then tuned as §4.3.1.5 says (the foot angle φ and the SOL's
tendon slack length l_t0 solved for the subject) and given its own reference equilibrium, the
QuietStanding (and PushRecovery) reference at a_MG = 0.13 (Table 5.2's quiet-standing row).

A draw whose tuning or reference equilibrium has no solution is rejected and the next one is
taken. Most rejections are MG muscle-tendon rest lengths l_t0 + l_m0 cos α0 too long for the
shank geometry, which is not drawn: the accepted subjects are the box of ranges truncated to the
anatomies the model can tune (about one draw in five is accepted; each subject's ``draw`` index
records how many were rejected before it).

Two cohorts ship with the package as CSV files in ``swaygym/data`` and regenerate byte for byte
from their seeds (``python -m swaygym.cohort`` rewrites them, ``--check`` compares):

- ``"test"``: 200 subjects from every default range. Training never draws from it: an env with
  ``randomize=True`` draws from the same ranges with its own seeded ChaCha streams, so training
  subjects are an independent draw (and, the parameters being continuous, distinct ones).
- ``"aged"``: 200 subjects as ``"test"`` but with both tendons' ε0 drawn from 5.5-9%, the upper part
  of Zajac's normal range: §5.1.4 raises ε0 from Thelen's 0.033 to 0.055, finds the maximum
  forward sway angle falls from 9.07° to 6.17°, and suggests that a tendon more compliant with
  age may be why older adults fall more (Thelen 2003: the tendon's stiffness falls with age).

Each subject also carries θ_max, the equilibrium angle at full activation a_MG = a_SOL = 1
(Table 5.2's last row, 9.07° in the thesis for the default subject), the limit of its forward
sway.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources

import numpy as np

from swaygym._core import Batch, Model, task_facts

#: The task whose reference equilibrium each subject carries (PushRecovery shares it).
TASK = "QuietStanding"

#: Parameters the §4.3.1.5 tuning solves for each subject (stored beside the drawn ones).
TUNED = ("foot_angle", "sol_lt0")


@dataclass(frozen=True)
class CohortSpec:
    """How a cohort is drawn."""

    #: The seed of its NumPy generator (PCG64 from ``SeedSequence(seed)``).
    seed: int
    #: Number of subjects.
    size: int
    #: Ranges that replace the defaults (name -> (low, high), SI units).
    ranges: tuple[tuple[str, float, float], ...] = ()
    #: One line on what it is, with its source.
    description: str = ""


#: The shipped cohorts. The seeds are arbitrary fixed numbers, used nowhere else.
COHORTS: dict[str, CohortSpec] = {
    "test": CohortSpec(
        seed=20_261_216,
        size=200,
        description="every default range (App. C, Zajac 1989, Robinovitch et al. 2002)",
    ),
    "aged": CohortSpec(
        seed=20_261_217,
        size=200,
        ranges=(("mg_eps0", 0.055, 0.09), ("sol_eps0", 0.055, 0.09)),
        description="as test, with both tendons' ε0 in 5.5-9% (the upper part of Zajac's 2-9%; "
        "§5.1.4's compliant tendon has 0.055)",
    ),
}


@dataclass(frozen=True)
class Subject:
    """One virtual subject."""

    #: Stable id (``"test-007"``).
    id: str
    #: Index of the accepted draw in the cohort's stream (earlier ones were rejected).
    draw: int
    #: The drawn parameters (name -> value, SI units, angles in rad).
    drawn: dict[str, float]
    #: The tuned parameters of :data:`TUNED` (rad, m).
    tuned: dict[str, float]
    #: Its reference state [θ, θ̇, l_mg, l_sol, a_mg, a_sol] (rad, rad/s, m, m, -, -).
    reference_state: tuple[float, ...]
    #: Its reference excitations [u_mg, u_sol].
    reference_excitation: tuple[float, ...]
    #: θ_max: the equilibrium angle at a_MG = a_SOL = 1 (deg; NaN where it does not solve).
    theta_max_deg: float

    @property
    def params(self) -> dict[str, float]:
        """The :class:`swaygym.Model` keywords of this subject (drawn and tuned), as an env's
        ``params=`` or ``reset(options={"params": ...})`` takes them."""
        return {**self.drawn, **self.tuned}


def ranges(name: str) -> dict[str, tuple[float, float]]:
    """The ranges cohort ``name`` is drawn from (name -> (low, high))."""
    spec = _spec(name)
    out = dict(Batch.default_ranges())
    for key, lo, hi in spec.ranges:
        if key not in out:
            raise ValueError(f"cohort {name!r}: {key!r} is not a drawn parameter of {list(out)}")
        out[key] = (lo, hi)
    return out


def _spec(name: str) -> CohortSpec:
    if name not in COHORTS:
        raise ValueError(f"cohort = {name!r} is not one of {list(COHORTS)}")
    return COHORTS[name]


def theta_max_deg(params: Mapping[str, float]) -> float:
    """θ_max (deg): the equilibrium angle at a_MG = a_SOL = 1 of the MG+SOL subject ``params``
    (Table 5.2's last row), NaN where it does not solve."""
    try:
        # params are the subject's floats, never force_length or method (hence the ignore)
        model = Model("MG+SOL", **params)  # type: ignore[arg-type]
        return math.degrees(model.equilibrium_activations(1.0, 1.0).state[0])
    except ValueError:
        return math.nan


def generate(name: str, size: int | None = None, progress: bool = False) -> list[Subject]:
    """Draw cohort ``name`` from its seed: the first ``size`` (default: all) subjects whose
    tuning and reference equilibrium solve. The env itself accepts or rejects each draw (a
    one-env batch resets to it), so every subject is one the env can run."""
    from tqdm import tqdm

    spec = _spec(name)
    size = spec.size if size is None else int(size)
    box = ranges(name)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(spec.seed)))
    batch = Batch(TASK, 1)
    batch.reset(seed=0)
    mask = np.ones(1)
    subjects: list[Subject] = []
    draw = -1
    with tqdm(total=size, desc=f"cohort {name}", unit="subject", disable=not progress) as bar:
        while len(subjects) < size:
            draw += 1
            drawn = {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in box.items()}
            try:
                batch.reset_envs(mask, seed=0, params=drawn)
            except ValueError:
                continue
            p = batch.params(0)
            tuned = {k: float(p[k]) for k in TUNED}
            subjects.append(
                Subject(
                    id=f"{name}-{len(subjects):03d}",
                    draw=draw,
                    drawn=drawn,
                    tuned=tuned,
                    reference_state=tuple(float(v) for v in p["reference_state"]),
                    reference_excitation=tuple(float(v) for v in p["reference_excitation"]),
                    theta_max_deg=theta_max_deg({**drawn, **tuned}),
                )
            )
            bar.update()
    return subjects


def _columns(subjects: Sequence[Subject]) -> list[str]:
    facts = task_facts()[TASK]
    first = subjects[0]
    return [
        "id",
        "draw",
        *first.drawn,
        *first.tuned,
        *(f"ref_{n}" for n in facts["obs_names"][: len(first.reference_state)]),
        *(f"ref_u_{m}" for m in facts["muscles"]),
        "theta_max_deg",
    ]


def to_csv(subjects: Sequence[Subject]) -> str:
    """The cohort as CSV text (floats written with ``repr``: exact, and the same on every
    machine)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(_columns(subjects))
    for s in subjects:
        values = [
            *s.drawn.values(),
            *s.tuned.values(),
            *s.reference_state,
            *s.reference_excitation,
            s.theta_max_deg,
        ]
        w.writerow([s.id, s.draw, *(repr(float(v)) for v in values)])
    return buf.getvalue()


def from_csv(text: str) -> list[Subject]:
    """Subjects from :func:`to_csv`'s text."""
    rows = list(csv.DictReader(io.StringIO(text)))
    if not rows:
        raise ValueError("the cohort file has no subjects")
    names = list(Batch.default_ranges())
    out = []
    for row in rows:
        out.append(
            Subject(
                id=row["id"],
                draw=int(row["draw"]),
                drawn={k: float(row[k]) for k in names},
                tuned={k: float(row[k]) for k in TUNED},
                reference_state=tuple(
                    float(v)
                    for k, v in row.items()
                    if k.startswith("ref_") and not k.startswith("ref_u_")
                ),
                reference_excitation=tuple(
                    float(v) for k, v in row.items() if k.startswith("ref_u_")
                ),
                theta_max_deg=float(row["theta_max_deg"]),
            )
        )
    return out


def filename(name: str) -> str:
    """The data file of cohort ``name`` in ``swaygym/data``."""
    _spec(name)
    return f"cohort_{name}.csv"


def load(name: str) -> list[Subject]:
    """The shipped cohort ``name`` (``"test"`` or ``"aged"``)."""
    text = resources.files("swaygym").joinpath("data", filename(name)).read_text()
    return from_csv(text)


__all__ = [
    "COHORTS",
    "CohortSpec",
    "Subject",
    "filename",
    "from_csv",
    "generate",
    "load",
    "ranges",
    "theta_max_deg",
    "to_csv",
]
