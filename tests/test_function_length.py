"""No function of the package (``envs/``) or the harness (``baselines/``) is longer than 80 lines.

A function is counted from its ``def`` (decorators excluded) to its last line, docstring and
comments included; nested functions count towards the function that holds them and on their own.
Tests are exempt.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIMIT = 80
TREES = (ROOT / "envs", ROOT / "baselines")


def long_functions(source: str, limit: int = LIMIT) -> list[tuple[str, int, int]]:
    """(name, first line, length) of every function of ``source`` longer than ``limit`` lines."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = (node.end_lineno or node.lineno) - node.lineno + 1
            if length > limit:
                out.append((node.name, node.lineno, length))
    return out


def test_checker_counts_from_def_to_the_last_line():
    body = "".join(f"    x{i} = {i}\n" for i in range(79))
    assert long_functions(f"@decorator\ndef f():\n{body}") == []  # 80 lines
    assert long_functions(f"def f():\n{body}    return 0\n") == [("f", 1, 81)]
    inner = "".join(f"        y{i} = {i}\n" for i in range(80))
    nested = f"def outer():\n    def inner():\n{inner}"
    assert long_functions(nested) == [("outer", 1, 82), ("inner", 2, 81)]


def test_no_function_over_80_lines():
    found = [
        f"{path.relative_to(ROOT)}:{line} {name} ({length} lines)"
        for tree in TREES
        for path in sorted(tree.rglob("*.py"))
        for name, line, length in long_functions(path.read_text())
    ]
    assert found == []
