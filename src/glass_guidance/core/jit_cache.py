"""The package's compile cache: once per machine, keyed on the sources compiled code uses.

Numba's own cache checks a cached function only against its own source file, so a kernel
that calls or inlines a kernel of another file ran stale code after that file was edited.
Here every compiled function of the package (and every integrator generated for a law ×
vehicle pair, :mod:`glass_guidance.sim.integrator`) is cached under a directory named after a
hash of the Numba and Python versions and of :func:`compiled_sources`: every module of the
package that imports Numba, and every package module those import, transitively (the
kernels, the templates, the constants and layouts they read at compile time). An edit to any
of them gives a fresh directory, so nothing stale is ever loaded and nothing needs deleting by
hand; an edit elsewhere (plots, the command line, the report, I/O) keeps the compiled code.
The ``cache=True`` functions of local modules outside the package (a plug-in's) are cached
there too, in a folder named after the hash of their module's sources and of every module it
imports (:mod:`glass_guidance.core.plugin_sources`); ``NUMBA_CACHE_DIR`` does not apply to
them.

Location: ``$GLASS_GUIDANCE_CACHE_DIR`` if set (``off`` disables the package's cache, Numba's
defaults then apply), else ``$XDG_CACHE_HOME/glass-guidance`` or ``~/.cache/glass-guidance``.
An unwritable location falls back to Numba's defaults (integrators are then compiled once per
process). Importing this module installs the locator; the package imports it first.

A cached function of the package is loaded without Numba's typing and lowering registries
(:class:`PackageFunctionCache`): a later process's first result no longer pays for them.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import sys
import threading
import time
import weakref
from pathlib import Path
from typing import Any

import numba
from numba.core import caching, dispatcher
from numba.core.runtime import rtsys

from glass_guidance.core import plugin_sources
from glass_guidance.core.plugin_sources import is_local, module_file, plugin_key, plugin_modules

__all__ = ["package_hash", "source_hash", "tree_stamp", "remembered_hash", "RACY_SECONDS",
           "compiled_sources", "cache_dir", "install", "PackageCacheLocator",
           "PackageFunctionCache", "adopt_plugin_caches"]

PACKAGE_DIR = Path(__file__).resolve().parents[1]


_NUMBA = re.compile(r"^[ \t]*(?:import|from)[ \t]+numba\b", re.M)
_FROM = re.compile(r"^[ \t]*from[ \t]+(glass_guidance(?:\.\w+)*)[ \t]+import[ \t]+"
                   r"(\([^)]*\)|[^\n]*)", re.M)
_IMPORT = re.compile(r"^[ \t]*import[ \t]+(glass_guidance(?:\.\w+)+)", re.M)


def _module_file(package_dir: Path, module: str) -> Path | None:
    """The file of ``module`` (``glass_guidance.a.b``) under ``package_dir``, if it is one."""
    base = package_dir.joinpath(*module.split(".")[1:])
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _imports(package_dir: Path, text: str) -> set[Path]:
    """The package files ``text`` imports (a module, or the submodules named in its list)."""
    modules = list(_IMPORT.findall(text))
    for module, names in _FROM.findall(text):
        listed = "\n".join(line.split("#")[0] for line in names.split("\n"))
        modules += [module, *(f"{module}.{name}" for name in re.findall(r"\w+", listed))]
    files = (_module_file(package_dir, module) for module in modules)
    return {path for path in files if path is not None}


def compiled_sources(package_dir: Path = PACKAGE_DIR) -> list[Path]:
    """The sources the compiled code depends on: each module that imports Numba and the
    package modules it imports, transitively (sorted)."""
    texts = {path: path.read_text(encoding="utf-8") for path in _sources(package_dir)}
    todo = [path for path, text in texts.items() if _NUMBA.search(text)]
    seen = set(todo)
    while todo:
        for dep in _imports(package_dir, texts[todo.pop()]):
            if dep not in seen and dep in texts:
                seen.add(dep)
                todo.append(dep)
    return sorted(seen)


def source_hash(package_dir: Path = PACKAGE_DIR) -> str:
    """SHA-256 (first 16 hex digits) of :func:`compiled_sources` (names and contents), Numba's
    and Python's versions."""
    h = hashlib.sha256(f"{numba.__version__} {sys.version}".encode())
    for path in compiled_sources(package_dir):
        h.update(str(path.relative_to(package_dir)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


#: a tree's stamp is remembered only once its newest file is this much older [s]: a file edited
#: again within one tick of a coarse file clock would keep its stamp (git's "racy" rule)
RACY_SECONDS = plugin_sources.RACY_SECONDS
_HASH = re.compile(r"[0-9a-f]{16}")


def _sources(package_dir: Path) -> list[Path]:
    """The ``.py`` files under ``package_dir`` (sorted; not a dangling link such as an
    editor's lock file ``.#kernels.py``)."""
    return sorted(path for path in package_dir.rglob("*.py") if path.is_file())


def tree_stamp(package_dir: Path = PACKAGE_DIR) -> tuple[str, float]:
    """SHA-256 (first 32 hex digits) of ``package_dir`` itself and the relative path, size and
    modification time [ns] of every ``.py`` file under it, with Numba's and Python's versions;
    and the newest modification time [s]. Any edit, addition or removal of a file changes it,
    and so does another location (two installs whose files share sizes and times, as in a
    store that sets every time to one value, are still told apart)."""
    h = hashlib.sha256(f"{numba.__version__} {sys.version} {package_dir.resolve()}".encode())
    newest = 0.0
    for path in _sources(package_dir):
        try:
            st = path.stat()
        except FileNotFoundError:  # removed since the listing: a change, stamped as one
            h.update(f"{path.relative_to(package_dir)}\0gone\0".encode())
            continue
        h.update(f"{path.relative_to(package_dir)}\0{st.st_size}\0{st.st_mtime_ns}\0".encode())
        newest = max(newest, st.st_mtime)
    return h.hexdigest()[:32], newest


def _cache_root() -> Path | None:
    """The root of the package's caches, or None when disabled (``off``)."""
    env = os.environ.get("GLASS_GUIDANCE_CACHE_DIR")
    if env is not None and env.strip().lower() in ("off", "0", "none", ""):
        return None
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "glass-guidance"


@functools.cache
def package_hash() -> str:
    """:func:`source_hash` of the installed package (the name of its cache directory), as
    :func:`remembered_hash` gives it."""
    return remembered_hash(PACKAGE_DIR, _cache_root())


def remembered_hash(package_dir: Path, root: Path | None) -> str:
    """:func:`source_hash` of ``package_dir``, remembered under ``root``.

    Reading and hashing the compiled sources took 33-45 ms of every process, so the hash is
    kept in ``root/source-stamps/`` against the tree's :func:`tree_stamp` (the files' sizes
    and modification times, as Numba checks its own cache, and the tree's location); a changed
    stamp computes it again. The hash is remembered only when every file was modified more
    than :data:`RACY_SECONDS` before the stamp was taken (the time read before the files) and
    the stamp is the same once the sources are hashed, so a file saved again while it was
    read, within one tick of a coarse file clock and at the same size, is never paired with
    the old hash. ``root = None``: computed every time.
    """
    now = time.time()  # before the files are looked at (git's racy rule)
    stamp, newest = tree_stamp(package_dir)
    memo = None if root is None else root / "source-stamps" / stamp
    if memo is not None:
        try:
            known = memo.read_text(encoding="ascii")
        except (OSError, UnicodeDecodeError):
            known = ""
        if _HASH.fullmatch(known):
            return known
    digest = source_hash(package_dir)
    # remembered only for a tree that was already old when it was stamped, and unchanged
    # while it was hashed
    if memo is not None and now - newest > RACY_SECONDS and tree_stamp(package_dir)[0] == stamp:
        try:
            memo.parent.mkdir(parents=True, exist_ok=True)
            tmp = memo.with_name(f".{stamp}.{os.getpid()}.tmp")
            tmp.write_text(digest, encoding="ascii")
            os.replace(tmp, memo)
        except OSError:
            pass  # not remembered: computed again next time
    return digest


@functools.cache
def cache_dir() -> Path | None:
    """This source tree's cache directory (created), or None when unavailable or disabled."""
    root = _cache_root()
    if root is None:
        return None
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
    """Numba cache locator for the package's files, its generated integrators, and the
    ``cache=True`` functions of local modules outside it (a plug-in's, and any whose sources
    :func:`~glass_guidance.core.plugin_sources.plugin_key` can key): under
    ``numba/_plugins``, in a folder named after that key, so the next process after an edit
    to any module it imports has a fresh cache. Numba's own locators key a function on its
    own file only, and a plug-in's loop compiled afresh after an edit two imports away would
    load a helper, stale, from them. A function is placed as it is decorated, and the
    functions of the modules it imports that were decorated before the package's import with
    it (:func:`adopt_plugin_caches`); not at all if one of those already loaded code from
    Numba's own cache."""

    def __init__(self, py_func: Any, py_file: str, plugin: str | None = None) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        #: whether it places a plug-in's function (loaded by Numba's own cache class)
        self.is_plugin = plugin is not None
        root = cache_dir()
        assert root is not None
        src = Path(py_file).resolve()
        if plugin is not None:
            sub = Path("numba") / "_plugins" / plugin
        elif src.is_relative_to(PACKAGE_DIR):
            sub = Path("numba") / src.parent.relative_to(PACKAGE_DIR)
        else:  # a generated integrator in the cache directory itself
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
        if src.is_relative_to(PACKAGE_DIR) or src.is_relative_to(root):
            return super().from_function(py_func, py_file)
        module = getattr(py_func, "__module__", None)
        if module is None or not src.is_file() or not is_local(src):
            return None  # an installed library's function: Numba's own locators
        key = plugin_key(module)
        if key is None or module_file(module) != src:
            return None  # sources it cannot key (see plugin_sources): Numba's own locators
        if not adopt_plugin_caches(plugin_modules(module)):
            return None  # it could inline code loaded from Numba's cache: not cached by us
        locator = cls(py_func, py_file, plugin=f"{module}-{key}")
        try:
            locator.ensure_cache_path()
        except OSError:
            return None
        return locator


def adopt_plugin_caches(modules: tuple[str, ...]) -> bool:
    """Place the ``cache=True`` functions of the plug-in's local ``modules`` (its
    :func:`~glass_guidance.core.plugin_sources.plugin_modules`) that Numba's own locators
    placed (decorated before the package's import) with :class:`PackageCacheLocator`; once
    per module (functions decorated later are placed as they are).

    False when one of them already loaded code from Numba's own cache in this process: that
    code may be stale (Numba checks a function only against its own file), and a loop
    compiled now would inline it, so it must not be cached. Only a module's own attributes
    are looked at: a function kept in a container or a class is not (see the docs)."""
    found = {name: sys.modules[name] for name in modules if name in sys.modules}
    names = set(found)
    with _ADOPTING:
        todo = [m for m in found.values() if m not in _ADOPTED]
        for module in todo:  # first whether each holds only fresh code, then the placing
            _ADOPTED[module] = not any(sum(fn.stats.cache_hits.values())
                                       for fn in _foreign(module, names))
        for module in todo:
            if _ADOPTED[module]:  # a module of fresh code only: its later loads keyed too
                for fn in _foreign(module, names):
                    fn.enable_caching()  # its placement comes back here: nothing left to do
        return all(_ADOPTED[m] for m in found.values())


def _foreign(module: Any, names: set[str]) -> list[Any]:
    """The compiled functions of ``module`` (defined in one of ``names``) that Numba's own
    cache locators placed."""
    found = []
    for value in list(vars(module).values()):
        if issubclass(type(value), dispatcher.Dispatcher) and \
                value.py_func.__module__ in names:
            impl = getattr(getattr(value, "_cache", None), "_impl", None)
            if impl is not None and not isinstance(impl.locator, PackageCacheLocator):
                found.append(value)
    return found


#: whether each module :func:`adopt_plugin_caches` looked at (the module object: another one
#: under the same name is looked at again) had only fresh code, and its lock
_ADOPTED: weakref.WeakKeyDictionary[Any, bool] = weakref.WeakKeyDictionary()
_ADOPTING = threading.RLock()


class PackageFunctionCache(caching.FunctionCache):
    """Numba's function cache for the package's functions; a hit loads without the registries.

    Numba's ``Cache.load_overload`` first refreshes the target context: it imports and
    installs every typing and lowering registry, ``numba.np.arraymath`` among them, whose BLAS
    probe imports ``scipy.linalg``. That was 0.23 s of a later process's 0.53 s first result.
    A cached function needs none of it: it is machine code, linked against Numba's runtime
    (NRT), which is initialised here instead. A miss compiles as Numba always does (its
    compiler refreshes the context itself), and so does a function of another package.
    """

    def load_overload(self, sig: Any, target_context: Any) -> Any:  # noqa: D102
        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)


_numba_enable_caching = dispatcher.Dispatcher.enable_caching


def _enable_caching(self: Any) -> None:
    """``Dispatcher.enable_caching``, then :class:`PackageFunctionCache` for the package's
    jitted functions (those :class:`PackageCacheLocator` places, a plug-in's excepted: they
    may use any of Numba, and a loop that inlines them loads as the package's). A
    ``vectorize`` kernel keeps Numba's cache: called from Python it builds its ufunc loop in
    every process, and that needs the registries anyway."""
    _numba_enable_caching(self)
    cache = self._cache
    locator = getattr(getattr(cache, "_impl", None), "locator", None)
    if type(cache) is caching.FunctionCache and isinstance(locator, PackageCacheLocator) \
            and not locator.is_plugin:
        cache.__class__ = PackageFunctionCache


def install() -> None:
    """Put :class:`PackageCacheLocator` first in Numba's locator list and load the package's
    cached functions with :class:`PackageFunctionCache` (once)."""
    classes = caching.CacheImpl._locator_classes
    if PackageCacheLocator not in classes:
        classes.insert(0, PackageCacheLocator)
    if dispatcher.Dispatcher.enable_caching is not _enable_caching and _lean_load_available():
        dispatcher.Dispatcher.enable_caching = _enable_caching  # type: ignore[method-assign]


def _lean_load_available() -> bool:
    """Whether this Numba has the internals :class:`PackageFunctionCache` uses (else Numba's
    own loader stays)."""
    return all(hasattr(cls, name) for cls, name in (
        (caching.Cache, "_load_overload"), (caching.Cache, "_guard_against_spurious_io_errors"),
        (caching.Cache, "_impl_class"), (caching.CacheImpl, "locator"), (rtsys, "initialize")))


install()  # importing this module (the package's first import) installs the locator
