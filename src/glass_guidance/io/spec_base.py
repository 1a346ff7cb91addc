"""What every input file shares: the error type, the strict section base, TOML reading."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["ScenarioError", "Spec", "Pos", "NonNeg", "Point2", "read_toml"]


class ScenarioError(ValueError):
    """A scenario (or other input file) is invalid; the message is one line naming the field."""


class Spec(BaseModel):
    """Base of every section: unknown keys, NaN/inf and silent type coercion are rejected."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True, frozen=True)


Pos = Annotated[float, Field(gt=0)]
NonNeg = Annotated[float, Field(ge=0)]
Point2 = Annotated[list[float], Field(min_length=2, max_length=2)]


def read_toml(path: str | Path, error: type[ValueError] = ScenarioError) -> dict[str, Any]:
    """Parse a TOML file; a missing, unreadable or malformed file raises ``error`` (one line)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise error(f"{path}: file not found") from None
    except OSError as exc:
        raise error(f"{path}: cannot read file ({exc.strerror})") from None
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise error(f"{path}: not valid TOML ({exc})") from None

