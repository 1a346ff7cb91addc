"""Table 1: initial conditions of the ideal-kinematics runs, computed from the start positions."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from glass_guidance.geometry.curves import Circle
from glass_guidance.reproduce import references as ref
from glass_guidance.reproduce._common import md_table, save_table

__all__ = ["section", "initial_conditions"]


def initial_conditions(curve: Circle, position: tuple[float, float]) -> dict[str, float]:
    """Range d0 [m], standoff error e0 [m] and LOS angle γ0 [deg] of a start ``position``."""
    x, y = position
    cx, cy = curve.center
    return {
        "x0_m": x,
        "y0_m": y,
        "d0_m": math.hypot(x - cx, y - cy),
        "e0_m": float(curve.error(x, y)),
        "gamma0_deg": math.degrees(math.atan2(y - cy, x - cx)),
    }


def section(out_dir: Path, progress: bool = False) -> str:
    """Compute Table 1 (plus Table 3's inside start), write CSV/MD, return Markdown."""
    curve = Circle(radius=ref.R_D)
    rows = []
    starts = (("outside", ref.START_OUTSIDE), ("inside", ref.START_INSIDE),
              ("inside (Table 3)", ref.START_INSIDE_TABLE3))
    for name, pos in starts:
        ours = initial_conditions(curve, pos)
        paper = ref.PAPER_TABLE1.get(name, {})
        row = {"start": name, **ours}
        for key in ("d0_m", "e0_m", "gamma0_deg"):
            p = paper.get(key, math.nan)
            row[f"{key}_paper"] = p
            row[f"{key}_diff"] = ours[key] - p
        rows.append(row)
    df = pd.DataFrame(rows)
    save_table(df, out_dir, "table1_initial_conditions")
    show = pd.DataFrame({
        "start": df["start"],
        "(x0, y0) [m]": [f"({x:g}, {y:g})" for x, y in zip(df.x0_m, df.y0_m, strict=True)],
        "d0 ours [m]": df.d0_m, "d0 paper [m]": df.d0_m_paper,
        "e0 ours [m]": df.e0_m, "e0 paper [m]": df.e0_m_paper,
        "γ0 ours [deg]": df.gamma0_deg, "γ0 paper [deg]": df.gamma0_deg_paper,
        "note": ["errata item 4 (e0 printed as 314.78°)", "",
                 "errata item 4 (Table 3's inside start)"][:len(df)],
    })
    table = md_table(show, default=".2f")
    worst = df[["d0_m_diff", "e0_m_diff", "gamma0_deg_diff"]].abs().max().max()
    return (
        "All three quantities are computed from the start position and the circle "
        f"r_d = {ref.R_D:g} m. Largest difference from the printed Table 1: {worst:.3f} "
        "(the paper rounds to two decimals).\n\n"
        + table
        + "\n*Errata item 4:* the paper prints e0 = \"314.78°\" for the outside start; it is "
        "314.78 m. Table 1's inside start is (45, −25) m, while Table 3 uses (50, −25) m "
        f"(d0 = {df.d0_m.iloc[2]:.2f} m, e0 = {df.e0_m.iloc[2]:.2f} m, last row; not in the "
        "paper's Table 1).\n"
    )
