"""The paper's errata in one place, as the reproduction report's closing notes.

Each note says what the paper prints, what is right, and how we know; the sections of the report
that meet an erratum name it ("errata item N"), and ``report.html`` links every such mention to
its note here. The numbers quoted are inputs (printed in the paper or measured by running the
authors' public MATLAB scripts for the circle case); the report computes its own beside them.
"""

from __future__ import annotations

__all__ = ["ERRATA_NOTES", "errata_markdown", "errata_anchor"]

#: item number -> (short title, note in Markdown)
ERRATA_NOTES: dict[int, tuple[str, str]] = {
    1: ("sign of the GLASS constraint",
        "The paper writes the constraint as cos λ − a sin λ = −σ(e) with σ(e) = −tanh(k_G e). "
        "Flown as printed it gives ė = +V tanh(k_G e): the error grows (the section on the "
        "printed sign shows it). "
        "The law that yields the paper's own reduced dynamics ė = −V tanh(k_G e), its "
        "comparative-study formula and the authors' code is cos λ − a sin λ = σ(e), solved as "
        "λ_d = −atan(a) + s·acos(σ/√(1 + a²)); with s = +1 the vehicle always progresses "
        "counter-clockwise. This package implements the corrected law."),
    2: ("tube size of Table 3",
        "The text states ε = 0.05 m, but Table 3's analytic times (25.519 s outside, 16.977 s "
        "inside) are those of ε = 0.5 m, which the authors' script also uses. With ε = 0.05 m "
        "the closed form gives 31.276 s and 22.734 s. Table 3 is reproduced with ε = 0.5 m and "
        "the 0.05 m values are shown beside it."),
    3: ("Table 3, outside rows 2 and 3 swapped",
        "The simulated times of the outside rows 2 and 3 appear swapped: the 90° heading "
        "mismatch (χ0 = −119.27°, λ0 = −90.21°) takes longer than the 60° one (χ0 = 90.73°). "
        "The row label \"−119.27.7\" is a typo for −119.27."),
    4: ("Table 1 start and unit",
        "Table 1's inside start is (45, −25) m (e0 = −148.52 m) while Table 3 starts inside at "
        "(50, −25) m; and the outside e0 printed as \"314.78°\" is 314.78 m."),
    5: ("steady bias of the first-order course loop",
        "The course loop χ̇ = sat(k_χ(χ_d − χ), ω_max) has no feed-forward of χ̇_d, so on the "
        "orbit χ lags χ_d by (V/r_d)/k_χ and the error settles at about (V/r_d)/(k_χ k_G) "
        "instead of 0: 0.0999 m for Table 3's gains (0.09995 m at 120 s in the authors' code). "
        "A 0.05 m tube is then never held. Feeding χ̇_d forward removes the bias."),
    6: ("the 6-DOF study",
        "The authors' 6-DOF script differs from the paper's text in two ways: it adds a "
        "phase-locked tangential speed schedule (V_t = sat(V0 − k_γ r_d wrap(γ − γ_ref), 0.5, "
        "4) with k_γ = 0.6 and γ_ref = (V0/r_d) t + γ0), and it applies the commanded thrust "
        "and moments to the body directly, using the rotor speeds (clipped to [0, 600] rad/s) "
        "only in the gyroscopic term. It starts at rest at (40, 0, 2) m with ψ0 = χ0 = χ_d(0) "
        "and integrates 140 s. Its reference numbers: standoff error 0.281 m at 140 s "
        "(0.273 m without the phase lock), first entry into the 0.5 m tube at 2.8 s, last "
        "crossing 18.7 s, altitude 9.999 m, peak roll and pitch 40.2°."),
}


def errata_anchor(item: int) -> str:
    """In-page anchor id of errata note ``item`` (``errata-3``)."""
    return f"errata-{item}"


def errata_markdown() -> str:
    """The notes as a Markdown section body (one ``### Errata item N — title`` per note)."""
    parts = []
    for n, (title, text) in ERRATA_NOTES.items():
        parts += [f"### Errata item {n} — {title}", "", text, ""]
    return "\n".join(parts)
