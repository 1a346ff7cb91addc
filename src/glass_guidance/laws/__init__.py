"""Guidance laws: relative state -> course command and its rate (compiled, vectorized).

GLASS supports circles, ellipses and Lamé curves; the baselines are defined on circles. Each
law is one module whose class registers itself (``@LAWS.register``); a new law is one new
module plus its name in :data:`LAW_MODULES`.
"""

import importlib

from glass_guidance.laws.base import LAWS, GuidanceLaw, LawCommand

#: the law modules, one per law; importing one registers its law (registry order = this order)
LAW_MODULES = ("glass", "arcsine", "lyapunov", "nelson", "l1_loiter", "npfg")
for _module in LAW_MODULES:
    importlib.import_module(f"{__name__}.{_module}")

from glass_guidance.laws.arcsine import Arcsine, matched_arcsine_gain  # noqa: E402
from glass_guidance.laws.glass import Glass  # noqa: E402
from glass_guidance.laws.l1_loiter import L1Loiter  # noqa: E402
from glass_guidance.laws.lyapunov import Lyapunov  # noqa: E402
from glass_guidance.laws.nelson import Nelson  # noqa: E402
from glass_guidance.laws.npfg import Npfg  # noqa: E402

__all__ = ["LAWS", "LAW_MODULES", "GuidanceLaw", "LawCommand", "Glass", "Arcsine",
           "matched_arcsine_gain", "Lyapunov", "Nelson", "L1Loiter", "Npfg"]
