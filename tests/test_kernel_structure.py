"""The simulator stays readable: no function of ``glass_guidance.sim`` is longer than 80 lines.

A function's length is counted from its ``def`` line to its last line (docstring, comments and
blank lines included; decorators not). The run loop is split into small inlined helpers
(``sim/integrator_template.py``) and the batch's options travel as named structures
(``sim/kernel.py``), so a long function there is a regression, not a necessity.
"""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path

import glass_guidance.sim

SIM = Path(glass_guidance.sim.__file__).parent
MAX_LINES = 80
#: ``{(file name, function name): why}`` for functions allowed to exceed MAX_LINES
EXCEPTIONS: dict[tuple[str, str], str] = {}


def long_functions(source: str, limit: int = MAX_LINES) -> list[tuple[str, int]]:
    """``(qualified name, lines)`` of every function (nested ones too) longer than ``limit``."""
    out = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}{child.name}"
                if not isinstance(child, ast.ClassDef):
                    lines = child.end_lineno - child.lineno + 1
                    if lines > limit:
                        out.append((name, lines))
                visit(child, name + ".")
            else:
                visit(child, prefix)

    visit(ast.parse(source), "")
    return out


def test_the_counter_sees_long_and_nested_functions():
    body = "\n".join(f"    x{i} = {i}" for i in range(10))
    src = textwrap.dedent("""
        def short():
            return 1


        class Holder:
            def method(self):
        {body2}

        def outer():
            def inner():
        {body3}
            return inner
        """).format(body2=textwrap.indent(body, "    "), body3=textwrap.indent(body, "        "))
    found = dict(long_functions(src, limit=5))
    assert set(found) == {"Holder.method", "outer", "outer.inner"}
    assert found["Holder.method"] == 11  # the def line and its ten statements
    assert found["outer"] > found["outer.inner"]
    assert long_functions(src, limit=20) == []


def test_no_simulator_function_is_longer_than_80_lines():
    files = sorted(SIM.glob("*.py"))
    assert any(p.name == "integrator_template.py" for p in files)
    over = [f"{p.name}: {name} ({lines} lines)" for p in files
            for name, lines in long_functions(p.read_text())
            if (p.name, name.split(".")[0]) not in EXCEPTIONS]
    assert not over, "functions over 80 lines in glass_guidance/sim: " + "; ".join(over)
