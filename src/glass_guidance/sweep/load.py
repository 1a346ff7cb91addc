"""Reading a sweep file: structure (:mod:`~.spec`), then every run's scenario (:mod:`~.expand`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from glass_guidance.io.scenario import ScenarioError, read_toml
from glass_guidance.sweep.expand import validate_spec
from glass_guidance.sweep.spec import SweepError, SweepSpec, read_sweep_dict

__all__ = ["parse_sweep", "load_sweep"]


def parse_sweep(data: dict[str, Any], source: str = "<sweep>",
                base_dir: str | Path | None = None) -> SweepSpec:
    """Validate a sweep given as nested dicts (parsed TOML); see :mod:`glass_guidance.sweep.spec`.

    Raises
    ------
    SweepError
        One line naming the offending field; raised before anything runs.
    """
    spec = read_sweep_dict(data, source, base_dir)
    try:
        validate_spec(spec)
    except SweepError as exc:
        if str(exc).startswith(f"{source}: "):
            raise
        raise SweepError(f"{source}: {exc}") from None
    except ScenarioError as exc:
        raise SweepError(f"{source}: {exc}") from None
    return spec


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a TOML sweep file (``base`` paths are relative to it).

    Raises
    ------
    SweepError
        Missing/invalid file or any invalid field (one-line message).
    """
    path = Path(path)
    return parse_sweep(read_toml(path, SweepError), str(path), base_dir=path.parent)
