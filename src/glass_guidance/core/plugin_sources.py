"""The sources a plug-in's compiled kernels depend on: the compile cache's key for them.

A kernel defined outside the package (a user's law or vehicle, in a module or a script) is
cached once per machine like the package's own when :func:`plugin_key` can name everything
its compiled code may read. The key is a hash of the source of the kernel's module and of
every module it imports, transitively, that is neither the package (whose sources name the
cache directory, :mod:`glass_guidance.core.jit_cache`) nor the standard library (Python's
version is in that name too): a local module by its path and contents, an installed one by
its distribution's name and version. A module that cannot be named so (no source file, as
in a notebook; an installed module of no known distribution) has no key, and code inlining
its kernels is compiled in memory, once per process.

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
import sys
import sysconfig
from pathlib import Path

__all__ = ["plugin_key", "plugin_modules", "module_file", "is_local"]

_PACKAGE = __name__.split(".")[0]
#: top-level names whose versions the cache directory's name already holds, or that compiled
#: code reads only through Numba (their versions are in the key below)
_KNOWN = {_PACKAGE, "numba", "llvmlite", "numpy"}
_INSTALLED = tuple(Path(p).resolve() for p in {
    sysconfig.get_paths()[k] for k in ("stdlib", "platstdlib", "purelib", "platlib")})


def module_file(name: str) -> Path | None:
    """The source file of module ``name`` (imported or importable), else None (a built-in,
    frozen or namespace module, a notebook's ``__main__``, or no such module)."""
    module = sys.modules.get(name)
    path = getattr(module, "__file__", None) if module is not None else None
    if path is None and module is None and name != "__main__":
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            spec = None
        path = spec.origin if spec is not None and spec.has_location else None
    if path is None or not str(path).endswith(".py"):
        return None
    file = Path(path).resolve()
    return file if file.is_file() else None


def is_local(file: Path) -> bool:
    """Whether ``file`` is a local source (not under the interpreter's library or
    site-packages directories)."""
    return not any(file.is_relative_to(root) for root in _INSTALLED)


def _package_of(name: str, file: Path) -> str:
    if name == "__main__":
        return getattr(sys.modules.get("__main__"), "__package__", None) or ""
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


def _version(top: str) -> str | None:
    dists = importlib.metadata.packages_distributions().get(top)
    if not dists:
        return None
    try:
        return ",".join(f"{d}=={importlib.metadata.version(d)}" for d in sorted(set(dists)))
    except importlib.metadata.PackageNotFoundError:
        return None


def plugin_key(name: str) -> str | None:
    """SHA-256 (first 16 hex digits) of what module ``name``'s compiled code may read (see
    the module docstring), or None when some of it cannot be named."""
    found = _walk(name)
    return None if found is None else found[0]


def plugin_modules(name: str) -> tuple[str, ...]:
    """The local modules :func:`plugin_key` hashed for module ``name`` (none without a key)."""
    found = _walk(name)
    return () if found is None else found[1]


@functools.cache
def _walk(name: str) -> tuple[str, tuple[str, ...]] | None:
    h = hashlib.sha256(f"numpy {importlib.metadata.version('numpy')}".encode())
    todo, seen, local = [name], {name}, []
    while todo:
        current = todo.pop()
        top = current.split(".")[0]
        if current != name and (top in _KNOWN or top in sys.stdlib_module_names):
            continue
        if current.startswith("<unresolved"):
            return None
        file = module_file(current)
        if file is None:
            if current == name:
                return None
            # a name imported from a module, not a module of its own (or not installed)
            h.update(f"absent {current}\n".encode())
            continue
        if not is_local(file):
            version = _version(top)
            if version is None:
                return None
            h.update(f"installed {top} {version}\n".encode())
            continue
        source = file.read_bytes()
        h.update(f"local {current} {file}\n".encode())
        h.update(hashlib.sha256(source).digest())
        local.append(current)
        try:
            tree = ast.parse(source, filename=str(file))
        except SyntaxError:
            return None
        for dep in sorted(_imported(current, file, tree) - seen):
            seen.add(dep)
            todo.append(dep)
    return h.hexdigest()[:16], tuple(local)
