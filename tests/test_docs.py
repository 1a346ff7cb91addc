"""The documentation cannot rot: tutorials run, public names have docstrings and are rendered,
stated numbers match the code, and nothing points outside the repository."""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import inspect
import os
import pkgutil
import re
import subprocess
import sys
import types
import typing
from pathlib import Path

import pytest

import glass_guidance

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TUTORIALS = sorted((DOCS / "tutorials").glob("*.py"))
#: tutorials that take more than ~20 s on 2 cores (mostly Numba compilation)
SLOW = {"tune_compare.py", "monte_carlo.py", "custom_law.py", "custom_vehicle.py",
        "rotorpy_flight.py", "missions.py"}
#: optional packages a tutorial needs
NEEDS = {"rotorpy_flight.py": "rotorpy", "monte_carlo.py": "distributed",
         "missions.py": "shapely"}


# ----------------------------------------------------------------------------- tutorials
def _params():
    out = []
    for path in TUTORIALS:
        marks = [pytest.mark.slow] if path.name in SLOW else []
        out.append(pytest.param(path, marks=marks, id=path.stem))
    return out


@pytest.mark.parametrize("script", _params())
def test_tutorial_runs(script: Path, tmp_path: Path) -> None:
    need = NEEDS.get(script.name)
    if need and importlib.util.find_spec(need) is None:
        pytest.skip(f"{script.name} needs the optional package {need}")
    env = {**os.environ, "GLASS_TUTORIAL_OUT": str(tmp_path), "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{script.name} failed:\n{proc.stdout}\n{proc.stderr}"


def test_every_tutorial_is_a_page_in_the_nav() -> None:
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    pages = {p: p.read_text(encoding="utf-8") for p in (DOCS / "tutorials").glob("*.md")}
    for script in TUTORIALS:
        include = f'--8<-- "docs/tutorials/{script.name}'
        hosts = [p for p, text in pages.items() if include in text]
        assert hosts, f"no tutorial page includes {script.name}"
        for page in hosts:
            assert f"tutorials/{page.name}" in nav, f"{page.name} is not in mkdocs.yml's nav"


def _line_count(script: str, section: str) -> int:
    text = (DOCS / "tutorials" / script).read_text(encoding="utf-8")
    body = text.split(f"# --8<-- [start:{section}]\n")[1].split(f"# --8<-- [end:{section}]")[0]
    return len(body.splitlines())


@pytest.mark.parametrize("script, section, pages", [
    ("custom_law.py", "law", ("architecture.md", "tutorials/custom-law.md")),
    ("custom_vehicle.py", "vehicle", ("architecture.md", "tutorials/custom-vehicle.md")),
])
def test_recipe_line_counts_stated_in_the_docs_are_current(script, section, pages) -> None:
    n = _line_count(script, section)
    for page in pages:
        text = (DOCS / page).read_text(encoding="utf-8")
        assert f"**{n} lines**" in text, f"{page} does not state the {n} lines of {script}"


# ----------------------------------------------------------------------------- docstrings
def _public_packages() -> list[types.ModuleType]:
    pkgs = [glass_guidance]
    for info in pkgutil.walk_packages(glass_guidance.__path__, "glass_guidance."):
        if info.ispkg:
            pkgs.append(importlib.import_module(info.name))
    return pkgs


def _public_namespaces() -> list[types.ModuleType]:
    """The package and each subpackage with an ``__all__``; for a subpackage without one, the
    modules directly inside it (their ``__all__`` is its public surface)."""
    out = []
    for pkg in _public_packages():
        if hasattr(pkg, "__all__"):
            out.append(pkg)
            continue
        for info in pkgutil.iter_modules(pkg.__path__, pkg.__name__ + "."):
            if not info.ispkg and not info.name.rsplit(".", 1)[1].startswith("_"):
                mod = importlib.import_module(info.name)
                if hasattr(mod, "__all__"):
                    out.append(mod)
    return out


def _is_api_object(obj: object) -> bool:
    """Functions, classes and compiled (Numba) functions; not constants or type aliases."""
    if typing.get_origin(obj) is not None or isinstance(obj, typing.TypeVar):
        return False
    if inspect.isclass(obj) or inspect.isfunction(obj):
        return True
    return callable(obj) and hasattr(obj, "__module__") and not isinstance(obj, types.ModuleType)


def _own_docstring(obj: object) -> str | None:
    """The object's own docstring; None when missing, inherited, or a dataclass's generated
    signature line."""
    doc = getattr(obj, "__doc__", None)
    if inspect.isclass(obj):
        if doc is None or obj.__dict__.get("__doc__") is None:
            return None
        if dataclasses.is_dataclass(obj) and doc.startswith(f"{obj.__name__}("):
            return None
    return doc if doc and doc.strip() else None


def missing_docstrings(namespace: types.ModuleType) -> list[str]:
    """``module.name`` of each public function/class of ``namespace.__all__`` without one."""
    out = []
    for name in namespace.__all__:
        obj = getattr(namespace, name)
        if _is_api_object(obj) and _own_docstring(obj) is None:
            out.append(f"{namespace.__name__}.{name}")
    return out


def test_the_docstring_check_catches_a_missing_docstring() -> None:
    mod = types.ModuleType("fake")

    def documented() -> None:
        """Has one."""

    def bare() -> None:
        pass

    @dataclasses.dataclass
    class Generated:
        x: int = 0

    class Inherits(ValueError):
        pass

    mod.__all__ = ["documented", "bare", "Generated", "Inherits", "CONSTANT"]
    mod.documented, mod.bare, mod.Generated, mod.Inherits = documented, bare, Generated, Inherits
    mod.CONSTANT = (1, 2)
    assert missing_docstrings(mod) == ["fake.bare", "fake.Generated", "fake.Inherits"]


def test_every_public_function_and_class_has_a_docstring() -> None:
    missing = [m for ns in _public_namespaces() for m in missing_docstrings(ns)]
    assert missing == [], f"public names without a docstring: {missing}"


def _api_hook() -> types.ModuleType:
    spec = importlib.util.spec_from_file_location("api_modules", DOCS / "hooks" / "api_modules.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _rendered_modules() -> set[str]:
    """Modules rendered with their members by the reference: a ``::: module`` directive, or a
    ``<!-- api: package -->`` placeholder (every public module of the package, see the hook)."""
    hook = _api_hook()
    out = set()
    for page in (DOCS / "reference").glob("*.md"):
        text = page.read_text(encoding="utf-8")
        for m in re.finditer(r"^::: ([\w.]+)\n((?:    .*\n)*)", text, flags=re.MULTILINE):
            if "members: false" not in m.group(2):
                out.add(m.group(1))
        for pkg in hook.PLACEHOLDER.findall(text):
            out.update(hook.public_modules(pkg))
    return out


def test_the_api_hook_finds_a_new_module(tmp_path, monkeypatch) -> None:
    hook = _api_hook()
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "listed.py").write_text('__all__ = ["a"]\n')
    (pkg / "new.py").write_text('__all__ = ["b"]\n')
    (pkg / "_private.py").write_text('__all__ = ["c"]\n')
    (pkg / "no_all.py").write_text("x = 1\n")
    monkeypatch.setattr(hook, "SRC", tmp_path)
    page = "::: pkg.listed\n\n<!-- api: pkg -->\n"
    assert hook.on_page_markdown(page, None, None, None) == "::: pkg.listed\n\n::: pkg.new\n"


def test_the_api_reference_renders_every_public_name() -> None:
    rendered = _rendered_modules()
    missing = []
    for ns in _public_namespaces():
        for name in ns.__all__:
            obj = getattr(ns, name)
            home = getattr(obj, "__module__", None)
            if not _is_api_object(obj) or not (home or "").startswith("glass_guidance"):
                continue
            if home not in rendered and ns.__name__ not in rendered:
                missing.append(f"{ns.__name__}.{name} (defined in {home})")
    assert missing == [], f"not rendered by any docs/reference page: {missing}"


def test_the_reference_index_lists_the_top_level_names() -> None:
    text = (DOCS / "reference" / "index.md").read_text(encoding="utf-8")
    missing = [n for n in glass_guidance.__all__ if f"[`{n}`]" not in text]
    assert missing == []


# ----------------------------------------------------------------------------- facts and links
def test_errata_page_states_the_reference_numbers_the_reproduction_uses() -> None:
    from glass_guidance.reproduce import references as ref

    text = (DOCS / "errata.md").read_text(encoding="utf-8")
    values = [v for pair in ref.PAPER_TABLE2.values() for v in pair]
    values += [row[-1] for row in ref.PAPER_TABLE3] + [row[-2] for row in ref.PAPER_TABLE3]
    missing = [v for v in values if f"{v:.3f}" not in text]
    assert missing == [], f"docs/errata.md lacks the reference values {missing}"


OUR_FILES = [*DOCS.rglob("*.md"), *DOCS.rglob("*.py"), ROOT / "mkdocs.yml",
             ROOT / "CHANGELOG.md", ROOT / "CITATION.cff"]


@pytest.mark.parametrize("path", OUR_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_docs_never_point_outside_the_repository_tree(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    assert "../shared" not in text and "shared/" not in text


def test_readme_draft_links_only_inside_the_repository() -> None:
    draft = DOCS / "_readme_draft.md"
    text = draft.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 150
    for target in re.findall(r"\]\(([^)]+)\)", text):
        assert "://" not in target and not target.startswith("/"), target
        path = (ROOT / target.split("#")[0]).resolve()
        assert path.is_relative_to(ROOT) and path.exists(), target


def test_pyproject_has_the_docs_extra_and_ci_gets_it() -> None:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]
    names = {re.split(r"[<>=\[ ]", req)[0] for req in extras["docs"]}
    assert {"mkdocs-material", "mkdocstrings-python"} <= names
    assert names <= {re.split(r"[<>=\[ ]", req)[0] for req in extras["test"]}
