"""The package's compile cache: once per machine, keyed on the package's own sources.

Numba's own cache checks a cached function only against its own source file, so a kernel
that calls or inlines a kernel of another file ran stale code after that file was edited.
Here every compiled function of the package (and every integrator generated for a law ×
vehicle pair, :mod:`glass_guidance.sim.integrator`) is cached under a directory named after a
hash of all the package's source files and of the Numba and Python versions: any edit to any
source gives a fresh directory, so nothing stale is ever loaded, and nothing needs deleting by
hand.

Location: ``$GLASS_GUIDANCE_CACHE_DIR`` if set (``off`` disables the package's cache, Numba's
defaults then apply), else ``$XDG_CACHE_HOME/glass-guidance`` or ``~/.cache/glass-guidance``.
An unwritable location falls back to Numba's defaults (integrators are then compiled once per
process). Importing this module installs the locator; the package imports it first.
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
from pathlib import Path
from typing import Any

import numba
from numba.core import caching

__all__ = ["package_hash", "cache_dir", "install"]

PACKAGE_DIR = Path(__file__).resolve().parents[1]


@functools.cache
def package_hash() -> str:
    """SHA-256 (first 16 hex digits) of every ``.py`` file of the package, Numba and Python."""
    h = hashlib.sha256(f"{numba.__version__} {sys.version}".encode())
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        h.update(str(path.relative_to(PACKAGE_DIR)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


@functools.cache
def cache_dir() -> Path | None:
    """This source tree's cache directory (created), or None when unavailable or disabled."""
    env = os.environ.get("GLASS_GUIDANCE_CACHE_DIR")
    if env is not None and env.strip().lower() in ("off", "0", "none", ""):
        return None
    if env:
        root = Path(env)
    else:
        base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        root = Path(base) / "glass-guidance"
    path = root / package_hash()
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError:
        return None
    return path


class PackageCacheLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """Numba cache locator for the package's files and its generated integrators."""

    def __init__(self, py_func: Any, py_file: str) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        root = cache_dir()
        assert root is not None
        src = Path(py_file).resolve()
        try:
            rel = src.parent.relative_to(PACKAGE_DIR)
            sub = Path("numba") / rel
        except ValueError:  # a generated integrator in the cache directory itself
            sub = Path("numba") / "_integrators"
        self._cache_path = str(root / sub)

    def get_cache_path(self) -> str:  # noqa: D102
        return self._cache_path

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> Any:  # noqa: D102
        root = cache_dir()
        if root is None:
            return None
        src = Path(py_file).resolve()
        if not (src.is_relative_to(PACKAGE_DIR) or src.is_relative_to(root)):
            return None  # somebody else's function: Numba's own locators
        return super().from_function(py_func, py_file)


def install() -> None:
    """Put :class:`PackageCacheLocator` first in Numba's locator list (once)."""
    classes = caching.CacheImpl._locator_classes
    if PackageCacheLocator not in classes:
        classes.insert(0, PackageCacheLocator)


install()  # importing this module (the package's first import) installs the locator
