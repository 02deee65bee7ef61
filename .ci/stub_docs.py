"""The extension's docstrings into its stub, so the docs site (which reads ``_core.pyi`` without
importing the extension) shows them.

The docstrings are written once, as ``///`` comments on the Rust items in src/python/; this
copies each one as the compiled ``swaygym._core`` reports it (``__doc__``) into the stub, as the
docstring of the same class, method, property or function. ``python .ci/stub_docs.py`` rewrites
``envs/swaygym/_core.pyi`` (then formats it with ruff); ``--check`` exits 1 and names each
docstring that differs (tests/test_core_facts.py runs the same check), so a changed Rust comment
cannot leave a stale copy.
"""

from __future__ import annotations

import argparse
import ast
import inspect
import sys
from pathlib import Path

STUB = Path(__file__).resolve().parents[1] / "envs" / "swaygym" / "_core.pyi"
#: Docstrings Python gives a slot it does not document (``__call__``'s "Call self as a function.").
_INHERITED = {object.__call__.__doc__, object.__new__.__doc__, object.__init__.__doc__}


def runtime_doc(core: object, path: tuple[str, ...]) -> str | None:
    """The cleaned ``__doc__`` of ``core.<path>`` (a property's from its descriptor), or None
    where the extension documents none."""
    obj: object = core
    for i, name in enumerate(path):
        owner = obj
        obj = vars(owner).get(name, None) if i and isinstance(owner, type) else None
        obj = obj if obj is not None else getattr(owner, name)
        obj = getattr(obj, "__func__", obj)  # a staticmethod's function
    doc = getattr(obj, "__doc__", None)
    if not doc or doc in _INHERITED:
        return None
    return inspect.cleandoc(doc)


def _documented(tree: ast.Module) -> list[tuple[tuple[str, ...], ast.AST]]:
    """(path, node) of each public class, method and function of the stub, in file order."""
    out: list[tuple[tuple[str, ...], ast.AST]] = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
            out.append(((node.name,), node))
        elif isinstance(node, ast.ClassDef):
            out.append(((node.name,), node))
            for f in node.body:
                if isinstance(f, ast.FunctionDef) and (
                    f.name == "__call__" or not f.name.startswith("_")
                ):
                    out.append(((node.name, f.name), f))
    return out


def _literal(doc: str, indent: str) -> str:
    """``doc`` as an indented triple-quoted docstring (backslashes kept as written)."""
    body = doc.replace("\\", "\\\\").replace('"""', '\\"\\"\\"')
    lines = body.splitlines()
    text = "\n".join([lines[0]] + [f"{indent}{ln}" if ln else "" for ln in lines[1:]])
    closing = f"\n{indent}" if len(lines) > 1 else ""
    return f'{indent}"""{text}{closing}"""'


def _stub_doc(node: ast.AST) -> str | None:
    body = getattr(node, "body", [])
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        value = body[0].value.value
        if isinstance(value, str):
            return inspect.cleandoc(value)
    return None


def drift(core: object, text: str) -> list[str]:
    """``core.<path>`` for each docstring of the stub ``text`` that is not the extension's."""
    tree = ast.parse(text)
    return [".".join(path) for path, node in _documented(tree)
            if _stub_doc(node) != runtime_doc(core, path)]  # fmt: skip


def rewrite(core: object, text: str) -> str:
    """The stub ``text`` with each documented item's docstring the extension's (a function with
    none keeps ``...``); the signatures and everything else unchanged."""
    lines = text.splitlines(keepends=True)
    edits: list[tuple[int, int, str]] = []  # lines[first:stop] = replacement (0-based)
    for path, node in _documented(ast.parse(text)):
        doc, old = runtime_doc(core, path), _stub_doc(node)
        first_body = node.body[0]  # type: ignore[attr-defined]
        indent = " " * (node.col_offset + 4)  # type: ignore[attr-defined]
        new = "" if doc is None else _literal(doc, indent) + "\n"
        if isinstance(node, ast.ClassDef):
            if old is not None:
                edits.append((first_body.lineno - 1, first_body.end_lineno, new))
            else:
                decorators = getattr(first_body, "decorator_list", [])
                at = min([first_body.lineno] + [d.lineno for d in decorators]) - 1
                edits.append((at, at, new))
            continue
        # the header is the text from `def` up to where the body (`...` or a docstring) starts
        head = lines[node.lineno - 1 : first_body.lineno]  # type: ignore[attr-defined]
        head[-1] = head[-1][: first_body.col_offset]
        header = "".join(head).rstrip()
        new = header + (" ...\n" if doc is None else "\n" + new)
        edits.append((node.lineno - 1, node.end_lineno, new))  # type: ignore[attr-defined]
    for first, stop, new in sorted(edits, reverse=True):
        lines[first:stop] = [new] if new else []
    return "".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python .ci/stub_docs.py", description=__doc__)
    p.add_argument("--check", action="store_true", help="exit 1 if a docstring differs")
    args = p.parse_args(argv)
    import swaygym._core as core

    text = STUB.read_text()
    if args.check:
        stale = drift(core, text)
        for name in stale:
            print(f"{STUB.name}: the docstring of {name} is not the extension's", file=sys.stderr)
        return 1 if stale else 0
    STUB.write_text(rewrite(core, text))
    import subprocess  # ruff's blank lines between documented stub functions

    return subprocess.run(["ruff", "format", "--quiet", str(STUB)], check=False).returncode


if __name__ == "__main__":
    sys.exit(main())
