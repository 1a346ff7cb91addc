"""Templates of compiled code specialised on named kernels, cached once per machine.

Numba inlines a kernel into a loop only when the kernel is a compile-time constant of that
loop (a global or a closure variable), and it cannot cache closures across processes. A
*template* is a module whose bindings block (between ``# >>> bindings`` and ``# <<< bindings``)
names the kernels it is specialised on. :func:`specialise` binds it: when every kernel is
:func:`cacheable` (importable by name from a module of this package, from a module it
specialised itself from one of the package's templates, or from a plug-in's module whose
sources :mod:`glass_guidance.core.plugin_sources` can key, the kernel compiled with
``cache=True``) and the compile cache is available (:mod:`glass_guidance.core.jit_cache`), the
bound template is written into the cache as a module and its functions compile with
``cache=True`` (the next process loads them). The text names the key of each plug-in module
it imports, so an edit to that module or to one it imports is a new module, compiled afresh.
Otherwise the same text runs in memory with the kernels bound as objects (a closure, a
notebook's kernel, one without ``cache=True``), compiled once per process.
The module's own bindings serve as placeholders, so a template is valid Python as it stands.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import sys
import threading
from pathlib import Path
from typing import Any

from glass_guidance.core import jit_cache
from glass_guidance.core.plugin_sources import module_file, plugin_key, plugin_modules

__all__ = ["specialise", "importable_name", "cacheable", "caches", "bound_source"]

_END = "# <<< bindings"
_PACKAGE = __name__.split(".")[0] + "."


def importable_name(fn: Any) -> tuple[str, str] | None:
    """``(module, name)`` of a compiled kernel importable by name, else None (a closure, a
    method, a notebook's kernel)."""
    fn = getattr(fn, "__func__", fn)
    py = getattr(fn, "py_func", None)
    if py is None:
        return None
    mod, name = py.__module__, py.__qualname__
    if "<" in name or "." in name or (mod == "__main__" and module_file(mod) is None):
        return None
    try:
        found = getattr(importlib.import_module(mod), name, None)
    except ImportError:
        return None
    return (mod, name) if found is fn else None


def cacheable(fn: Any) -> bool:
    """Whether a kernel may be compiled into the on-disk cache.

    A kernel importable by name from a module of this package, or from a module
    :func:`specialise` wrote into the cache from a template of this package (bound only to
    cacheable kernels, and to a header the package's own code writes, so covered by the same
    key); or a plug-in's kernel: importable by name, compiled with ``cache=True`` (its author
    accepts that a global computed at import is frozen into cached code) and from a module
    whose sources :func:`~glass_guidance.core.plugin_sources.plugin_key` names, which the
    cached text then carries (:func:`bound_source`). The cache directory is keyed on the
    package's compiled sources (:func:`glass_guidance.core.jit_cache.compiled_sources`), the
    plug-in's text on its own; any other kernel (a closure, one without ``cache=True``, one
    from a notebook) is compiled in memory, once per process, and never runs stale."""
    found = importable_name(fn)
    if found is None:
        return False
    module = sys.modules.get(found[0])
    path = getattr(module, "__file__", None)
    if path is None:
        return False
    if found[0] in _TRUSTED or Path(path).resolve().is_relative_to(jit_cache.PACKAGE_DIR):
        return True
    # a plug-in's: its sources keyed still (none edited since), its callees' caches keyed as
    # it is and none of them loaded from Numba's own cache, and its own cache placed with the
    # key (which a kernel without cache=True, code exec'd from another text than its module's
    # file, or one specialised from a template outside the package never is)
    if plugin_key(found[0]) is None or not jit_cache.adopt_plugin_caches(
            plugin_modules(found[0])):
        return False
    impl = getattr(getattr(getattr(fn, "__func__", fn), "_cache", None), "_impl", None)
    locator = getattr(impl, "locator", None)
    return isinstance(locator, jit_cache.PackageCacheLocator) and locator.is_plugin


def caches(kernels: dict[str, Any]) -> bool:
    """Whether :func:`specialise` writes a template bound to ``kernels`` into the compile cache:
    the cache is available and every kernel is :func:`cacheable`."""
    return jit_cache.cache_dir() is not None and all(cacheable(fn) for fn in kernels.values())


#: held while a specialised module runs (re-entrant: a template may specialise another)
_IMPORTING = threading.RLock()
#: the cached modules specialised here from a template of this package: their functions are
#: as cacheable as the package's own (:func:`cacheable`)
_TRUSTED: set[str] = set()


def _body(template: Path) -> str:
    text = template.read_text()
    return text[text.index(_END) + len(_END):]


def bound_source(template: Path, kernels: dict[str, Any], header: str, cache: bool) -> str:
    """The template's text with its bindings: ``kernels`` imported by name (``cache``) or left
    to the namespace, then ``CACHE`` and the caller's ``header`` lines."""
    lines = []
    if cache:
        for var, fn in kernels.items():
            mod, name = importable_name(fn)  # type: ignore[misc]
            lines.append(f"from {mod} import {name} as {var}")
            if not (mod.startswith(_PACKAGE) or mod in _TRUSTED):
                lines.append(f"# the sources of {mod}: {plugin_key(mod)}")
    lines.append(f"CACHE = {cache}")
    return "\n".join(lines) + "\n" + header + "\n" + _body(template)


def specialise(template: Path, kernels: dict[str, Any], header: str = "") -> dict[str, Any]:
    """The namespace of ``template`` bound to ``kernels`` (``{binding name: dispatcher}``).

    ``header`` is Python text placed after the bindings (flags, small adapters). Cached as a
    module under the compile cache when possible (see the module docstring).
    """
    root = jit_cache.cache_dir()
    if root is not None and caches(kernels):
        text = bound_source(template, kernels, header, cache=True)
        digest = hashlib.sha256(text.encode()).hexdigest()[:24]
        folder = root / "specialised"
        path = folder / f"{template.stem}_{digest}.py"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if not path.exists():
                tmp = folder / f".{path.name}.{os.getpid()}.tmp"
                tmp.write_text(text)
                os.replace(tmp, path)  # atomic: concurrent processes write the same text
        except OSError:
            pass
        else:
            name = f"glass_guidance_specialised_{template.stem}_{digest}"
            with _IMPORTING:  # another thread sees the module only once it has run
                if name not in sys.modules:
                    spec = importlib.util.spec_from_file_location(name, path)
                    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
                    sys.modules[name] = module
                    try:
                        spec.loader.exec_module(module)  # type: ignore[union-attr]
                    except BaseException:
                        del sys.modules[name]
                        raise
                    if template.resolve().is_relative_to(jit_cache.PACKAGE_DIR):
                        _TRUSTED.add(name)
                namespace = vars(sys.modules[name])
            # bound to these very kernels (a kernel reloaded unchanged is another object,
            # which the module imported before would not be: it runs in memory instead)
            if all(namespace.get(var) is getattr(fn, "__func__", fn)
                   for var, fn in kernels.items()):
                return namespace
    namespace = {**{k: getattr(v, "__func__", v) for k, v in kernels.items()},
                 "__name__": f"glass_guidance_local_{template.stem}"}
    code = bound_source(template, kernels, header, cache=False)
    exec(compile(code, f"<glass_guidance {template.stem}>", "exec"), namespace)  # noqa: S102
    return namespace
