"""The Python examples under examples/ run and do what they say."""

from __future__ import annotations

import runpy
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_guidance_loop_converges(capsys):
    runpy.run_path(str(EXAMPLES / "guidance_loop.py"), run_name="__main__")
    out = capsys.readouterr().out
    e = float(out.split("e = ")[1].split(" m")[0])
    assert abs(e) < 0.05  # the README's step-by-step loop settles on the circle
