"""The sources a plug-in's compiled kernels depend on: the compile cache's key for them.

A kernel defined outside the package (a user's law or vehicle, in a module or a script) is
cached once per machine like the package's own when :func:`plugin_key` can name everything
its compiled code may read. The key is a hash of NumPy's version, of the source of the
kernel's module and of every module it imports, transitively, that is neither the package,
Numba (their sources and version name the cache directory,
:mod:`glass_guidance.core.jit_cache`) nor the standard library (Python's version is in that
name too): a local module by its path and contents, an installed one by its distribution's
name, version and file records (``RECORD``). A module that cannot be named so (no source
file, as in a notebook; a local extension module; an installed module of no known
distribution, or one without records) has no key, and code inlining its kernels is compiled
in memory, once per process. The key describes the sources as the process imported them:
computed once per module object, it is None once a file it read changed, and so is the key
of sources modified after the process started (less :data:`RACY_SECONDS`; a forked child's
from the process it was forked from), whose code in memory may predate the edit. Without
``/proc`` (macOS, Windows) the start is this module's import, and modules imported before it
(a script, a plug-in importing the package at its top) get no key. A top-level import not
found (``sys.path`` may still change) gives no key either.

The imports are read from the source (``import`` and ``from ... import`` statements anywhere
in it, relative ones resolved against the module's package), not from what ran: a module
imported only conditionally still joins the key, which can only make the key change more
often than it must. What the source alone does not show is not covered: a kernel's global
computed at import from a data file or the environment is frozen into its compiled code, as
with Numba's own ``cache=True``, which is why only kernels compiled with ``cache=True`` are
cached (:func:`glass_guidance.core.specialise.cacheable`).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib.metadata
import importlib.util
import os
import site
import sys
import sysconfig
import threading
import time
from pathlib import Path
from typing import Any

from glass_guidance.core.interrupts import raise_if_interrupt

__all__ = ["plugin_key", "plugin_modules", "module_file", "is_local"]

_PACKAGE = __name__.split(".")[0]
#: top-level names keyed elsewhere: the package (the cache directory's name), Numba and
#: llvmlite (Numba's version is in that name too), NumPy (its version opens every key below)
_KNOWN = {_PACKAGE, "numba", "llvmlite", "numpy"}


@functools.cache
def _installed() -> tuple[Path, ...]:
    """The interpreter's library and site-packages directories, the user's and the
    distribution's (``dist-packages``) too (read once: 20 ms)."""
    paths = sysconfig.get_paths()
    roots = [paths[k] for k in ("stdlib", "platstdlib", "purelib", "platlib")]
    roots += [*site.getsitepackages(), site.getusersitepackages()]
    return tuple(Path(p).resolve() for p in roots)


def _find_spec(name: str) -> Any:
    """The spec of module ``name``, found without importing it or its parent packages (as
    ``importlib.util.find_spec`` would for a dotted name), or None."""
    module = sys.modules.get(name)
    if module is not None:
        return getattr(module, "__spec__", None)
    parent = name.rpartition(".")[0]
    try:
        if not parent:
            return importlib.util.find_spec(name)  # a top-level name imports nothing
        pmod = sys.modules.get(parent)
        if pmod is not None:
            search = getattr(pmod, "__path__", None)
        else:
            pspec = _find_spec(parent)
            search = None if pspec is None else pspec.submodule_search_locations
        if search is None:
            return None  # the parent is not a package: ``name`` is an attribute of it
        for finder in sys.meta_path:
            find = getattr(finder, "find_spec", None)
            spec = find(name, list(search)) if find is not None else None
            if spec is not None:
                return spec
    except Exception as exc:  # a finder's own failure: found nothing
        raise_if_interrupt(exc)
        return None
    return None


def _locate(name: str) -> tuple[str, Path | None]:
    """``("source", file)`` for a module with a ``.py`` source, ``("other", file)`` for one
    with another file (an extension, bytecode only), ``("nofile", None)`` for one without (a
    namespace package, a built-in, a notebook's ``__main__``), ``("missing", None)``."""
    module = sys.modules.get(name)
    if module is not None:
        path = getattr(module, "__file__", None)
        if path is None:
            return "nofile", None
    elif name == "__main__":
        return "missing", None
    else:
        spec = _find_spec(name)
        if spec is None:
            return "missing", None
        if not spec.has_location or spec.origin is None:
            return "nofile", None
        path = spec.origin
    file = Path(path).resolve()
    if not file.is_file():
        return "nofile", None
    return ("source" if file.suffix == ".py" else "other"), file


def module_file(name: str) -> Path | None:
    """The ``.py`` source of module ``name`` (imported, or found without importing it), else
    None (a built-in, extension or namespace module, a notebook's ``__main__``, none such)."""
    kind, file = _locate(name)
    return file if kind == "source" else None


def is_local(file: Path) -> bool:
    """Whether ``file`` is a local source (not under the interpreter's library or
    site-packages directories)."""
    return not any(file.is_relative_to(root) for root in _installed())


def _package_of(name: str, file: Path) -> str:
    """The package a relative import in module ``name`` (source ``file``) is resolved in."""
    package = getattr(sys.modules.get(name), "__package__", None)
    if isinstance(package, str):
        return package
    if name in ("__main__", "__mp_main__"):
        return ""
    return name if file.name == "__init__.py" else name.rpartition(".")[0]


def _imported(name: str, file: Path, tree: ast.AST) -> set[str]:
    """The module names ``tree`` (module ``name``'s source) imports: each dotted prefix of an
    ``import a.b``, and for ``from a import x`` both ``a`` and ``a.x`` (a submodule or not)."""
    package = _package_of(name, file)
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            bases = [alias.name for alias in node.names]
            subs: list[str] = []
        elif isinstance(node, ast.ImportFrom):
            base = "." * node.level + (node.module or "")
            try:
                base = importlib.util.resolve_name(base, package) if node.level else base
            except (ImportError, ValueError):
                found.add(f"<unresolved {base}>")
                continue
            bases = [base]
            subs = [f"{base}.{alias.name}" for alias in node.names if alias.name != "*"]
        else:
            continue
        for dotted in bases:
            parts = dotted.split(".")
            found.update(".".join(parts[:i]) for i in range(1, len(parts) + 1))
        found.update(subs)
    return found


#: a file clock's coarsest tick [s]: a file saved within it of a time may read as saved before
#: it (one-second and two-second file systems; git's "racy" rule)
RACY_SECONDS = 2.0


def _stat_of(pid: str) -> list[str]:
    """The fields of ``/proc/<pid>/stat`` after the command name (field 3 onwards)."""
    with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
        return f.read().rsplit(")", 1)[1].split()


def _image(pid: str) -> tuple[str, bytes]:
    """The executable and command line of process ``pid``: a forked child shares both."""
    with open(f"/proc/{pid}/cmdline", "rb") as f:
        return os.readlink(f"/proc/{pid}/exe"), f.read()


def _process_start() -> tuple[int, bool]:
    """The start [ns since the epoch] of this process or, for a forked child (the same
    executable and command line as its parent), of the first process it was forked from,
    which imported the modules it inherited: from ``/proc`` (Linux; rounded down), else the
    time this module was imported; and whether it came from ``/proc``."""
    try:
        with open("/proc/stat", encoding="ascii") as f:
            boot = next(int(line.split()[1]) for line in f if line.startswith("btime "))
        pid, fields = "self", _stat_of("self")
        while int(fields[1]) > 1:  # field 4: the parent
            parent = fields[1]
            try:
                if _image(parent) != _image(pid):
                    break
                pid, fields = parent, _stat_of(parent)
            except OSError:  # the parent is gone or not ours to read
                break
        ticks = int(fields[19])  # field 22: the start, in clock ticks after the boot
        return boot * 10**9 + ticks * 10**9 // os.sysconf("SC_CLK_TCK"), True
    except (OSError, ValueError, IndexError, StopIteration):
        return time.time_ns(), False


#: a source modified after this [ns] may not be the code the process runs (edited since it was
#: imported): it gives no key; without ``/proc``, modules imported before this one give none
_START_NS, _START_KNOWN = _process_start()
_START = _START_NS - int(RACY_SECONDS * 1e9)
_BEFORE = frozenset(sys.modules) if not _START_KNOWN else frozenset()

_LOCK = threading.Lock()
_Found = tuple[str | None, tuple[str, ...], tuple[tuple[Path, int, int], ...]]
#: ``{module: (module object, (key or None, local modules, ((file, size, mtime_ns), ...)))}``
_KEYS: dict[str, tuple[Any, _Found]] = {}


def _stamp(file: Path) -> tuple[Path, int, int]:
    """``(file, size, modification time [ns])``; -1, -1 for a file that cannot be read."""
    try:
        st = file.stat()
    except OSError:
        return file, -1, -1
    return file, st.st_size, st.st_mtime_ns


def _current(name: str) -> tuple[str | None, tuple[str, ...]]:
    """The key and local modules of ``name``, computed once per module object under that
    name; none once a file it read changed (the code in memory may predate the edit)."""
    module = sys.modules.get(name)
    with _LOCK:
        entry = _KEYS.get(name)
    if entry is None or entry[0] is not module:  # another module under that name: its own
        try:
            found = _walk(name)
        except Exception as exc:  # an unreadable source, a finder's failure: no key
            raise_if_interrupt(exc)
            found = (None, (), ())
        with _LOCK:
            entry = _KEYS.get(name)
            if entry is None or entry[0] is not module:
                entry = _KEYS[name] = (module, found)
    key, local, stamps = entry[1]
    if key is not None and not all(_stamp(st[0]) == st for st in stamps):
        return None, ()
    return key, local


def plugin_key(name: str) -> str | None:
    """SHA-256 (first 16 hex digits) of what module ``name``'s compiled code may read (see
    the module docstring), or None when some of it cannot be named."""
    return _current(name)[0]


def plugin_modules(name: str) -> tuple[str, ...]:
    """The local modules :func:`plugin_key` hashed for module ``name`` (none without a key)."""
    return _current(name)[1]


def _walk(name: str) -> _Found:
    """The key, local modules and stamps of the local files read for module ``name``."""
    h = hashlib.sha256(f"numpy {importlib.metadata.version('numpy')}".encode())
    todo, seen, local, stamps = [name], {name}, [], []
    while todo:
        current = todo.pop()
        top = current.split(".")[0]
        if current != name and top in _KNOWN:
            continue
        if current.startswith("<unresolved"):
            return None, (), ()
        kind, file = _locate(current)
        if top in sys.stdlib_module_names and (file is None or not is_local(file)):
            continue  # the standard library (a local module of its name is read below)
        if kind == "missing" and "." not in current:
            return None, (), ()  # not found yet (sys.path may change): no key
        if kind in ("missing", "nofile"):
            if current == name:
                return None, (), ()
            # a name imported from a module rather than a module, or a namespace package
            # (its submodules are walked by their own names)
            h.update(f"{kind} {current}\n".encode())
            continue
        assert file is not None
        if not is_local(file):
            version = _version(top)
            if version is None:
                return None, (), ()
            h.update(f"installed {top} {version}\n".encode())
            continue
        if kind != "source":
            return None, (), ()  # a local extension or bytecode: its source is not ours to read
        stamp = _stamp(file)
        if stamp[2] >= _START or current in _BEFORE:
            return None, (), ()  # edited since the process started: maybe not what runs
        module = sys.modules.get(current)
        if module is not None and Path(getattr(module, "__file__", "") or "").resolve() != file:
            return None, (), ()
        stamps.append(stamp)
        source = file.read_bytes()
        h.update(f"local {current} {file}\n".encode())
        h.update(hashlib.sha256(source).digest())
        local.append(current)
        for dep in sorted(_imported(current, file, ast.parse(source, str(file))) - seen):
            seen.add(dep)
            todo.append(dep)
    return h.hexdigest()[:16], tuple(local), tuple(stamps)


@functools.cache
def _version(top: str) -> str | None:
    """``name==version`` and a hash of the file records of the distributions that install the
    top-level module ``top`` (a reinstall at the same version with other files changes it),
    or None (none found, or one without records)."""
    try:  # most distributions are named as their module: one record read
        dist = importlib.metadata.distribution(top)
        if any(f.parts and f.parts[0] in (top, f"{top}.py") for f in dist.files or ()):
            return _record(dist)
    except importlib.metadata.PackageNotFoundError:
        pass
    names = sorted(set(_owners().get(top, ())))  # every distribution's records (0.3 s here)
    try:
        found = [_record(importlib.metadata.distribution(n)) for n in names]
    except importlib.metadata.PackageNotFoundError:
        return None
    return None if not found or None in found else ",".join(f for f in found if f)


def _record(dist: Any) -> str | None:
    """``name==version`` of ``dist`` and a hash of its ``RECORD`` (None without one)."""
    record = dist.read_text("RECORD")
    if record is None:
        return None
    digest = hashlib.sha256(record.encode()).hexdigest()[:16]
    return f"{dist.metadata['Name']}=={dist.version} {digest}"


@functools.cache
def _owners() -> dict[str, list[str]]:
    """``{top-level module: [distribution, ...]}`` of every installed distribution."""
    return dict(importlib.metadata.packages_distributions())
