"""The repository cites what it rests on, and nothing in it points outside it.

- No tracked text file names a path in the development machine's shared folder (it is not in
  the repository): the thesis is cited as G. A. Mohammed, *Modelling, Analysis and Feedback Control
  Design for Upright Standing Sways*, PhD thesis, University of Hull, 2017, and its tables ship in
  ``swaygym/data``.
- ``CITATION.cff`` is valid Citation File Format 1.2.0: against the schema that cffconvert ships
  where cffconvert is installed, and always for the schema's required keys and the thesis
  reference.
"""

import json
import re
import subprocess
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
CFF = ROOT / "CITATION.cff"
FULL = (
    "Modelling, Analysis and Feedback Control Design for Upright Standing Sways",
    "University of Hull",
    "2017",
)
#: The keys CFF 1.2.0 requires (its schema's ``required``).
REQUIRED = {"cff-version", "message", "title", "authors"}


def tracked_text_files():
    """Every file git tracks under the checkout, read as UTF-8 (binary files left out)."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True, text=True
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    for name in filter(None, out.split("\0")):
        path = ROOT / name
        if not path.is_file():
            continue
        data = path.read_bytes()
        if b"\0" in data:
            continue
        try:
            yield name, data.decode("utf-8")
        except UnicodeDecodeError:
            continue


def test_no_tracked_file_points_at_shared():
    # the pattern is built so that this file does not match itself
    pattern = re.compile(r"(?<![\w.-])" + "shared" + r"/")
    hits = [
        f"{name}:{i}: {line.strip()[:120]}"
        for name, text in tracked_text_files()
        for i, line in enumerate(text.splitlines(), 1)
        if pattern.search(line)
    ]
    assert hits == [], "\n".join(hits)


def test_the_pattern_catches_a_pointer_and_spares_other_words():
    pattern = re.compile(r"(?<![\w.-])" + "shared" + r"/")
    assert pattern.search("the thesis (`" + "shared" + "/seed/thesis.txt`)")
    assert not pattern.search("a shared pool; shared_memory/; not_shared/x")


@pytest.mark.parametrize(
    "name", ["README.md", "docs/model.md", "docs/thesis.md", "docs/benchmark.md", "src/lib.rs"]
)
def test_the_thesis_is_cited_in_full_where_the_model_is_introduced(name):
    text = " ".join((ROOT / name).read_text().replace("//!", " ").split())
    assert all(part in text for part in FULL), name


def test_the_package_docstring_cites_the_thesis_in_full():
    import swaygym

    text = " ".join((swaygym.__doc__ or "").split())
    assert all(part in text for part in FULL)


def cff():
    return yaml.safe_load(CFF.read_text())


def test_citation_cff_has_the_required_keys_and_cites_the_thesis():
    doc = cff()
    assert REQUIRED <= set(doc)
    assert doc["cff-version"] == "1.2.0"
    assert doc["authors"] and all(isinstance(a, dict) and a for a in doc["authors"])
    (thesis,) = [r for r in doc.get("references", []) if r.get("type") == "thesis"]
    assert thesis["title"] == FULL[0]
    assert thesis["institution"]["name"] == FULL[1]
    assert str(thesis["year"]) == FULL[2]
    assert thesis["authors"][0]["family-names"] == "Mohammed"
    # the protocol version papers cite
    assert any(i.get("value") == "SwayGym protocol v1" for i in doc.get("identifiers", []))


def test_citation_cff_is_valid_against_the_cff_1_2_0_schema():
    jsonschema = pytest.importorskip("jsonschema")
    cffconvert = pytest.importorskip("cffconvert", reason="the CFF schema ships with cffconvert")
    schema_file = Path(cffconvert.__file__).parent / "schemas" / "1.2.0" / "schema.json"
    schema = json.loads(schema_file.read_text())
    assert set(schema["required"]) == REQUIRED
    jsonschema.Draft7Validator(schema).validate(cff())
