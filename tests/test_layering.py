"""The layering rules of CONTRIBUTING.md, checked on the sources' imports.

- ``ddmr`` never imports ``firmware_sim``: the emulator is a client of the
  controller's public API, registered with the CLI through an entry point.
- Nothing outside ``ddmr`` imports a private module of it (``ddmr._core``,
  ``ddmr._args``, ...).
- The vendor-neutral layers (the runner, the axis bus, arming, supervision,
  the driver seams and the emulator's core) import no vendor's driver
  package (``ddmr.can.drivers.<vendor>``, ``firmware_sim.drivers.<vendor>``),
  neither directly nor through the modules they import; they reach a vendor
  only through its registry, by name.
- No import cycles among the modules of ``ddmr`` and ``firmware_sim``,
  counting imports inside functions too (a lazy import hides a cycle, it does
  not remove it); imports under ``if TYPE_CHECKING:`` are for the type
  checker only and do not count, nor does a module's use of its own parent
  packages (Python runs a package's ``__init__`` before any of its
  submodules, whatever the submodule imports).
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = {"ddmr": ROOT / "python" / "ddmr", "firmware_sim": ROOT / "firmware_sim"}


def _module_name(package: str, path: Path) -> str:
    rel = path.relative_to(PACKAGES[package]).with_suffix("")
    parts = [package, *rel.parts]
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _sources() -> dict[str, Path]:
    out = {}
    for package, folder in PACKAGES.items():
        for path in sorted(folder.rglob("*.py")):
            out[_module_name(package, path)] = path
    return out


SOURCES = _sources()


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(module: str, path: Path) -> Iterator[tuple[str, int]]:
    """Every module ``module`` imports (absolute names), with the line."""
    tree = ast.parse(path.read_text(), filename=str(path))
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for inner in node.body:
                skip.update(id(n) for n in ast.walk(inner))
    is_pkg = path.name == "__init__.py"
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base if is_pkg else base[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            yield target, node.lineno
            # `from pkg import mod` imports the submodule pkg.mod when it is one.
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                if sub in SOURCES:
                    yield sub, node.lineno


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in SOURCES}
    for module, path in SOURCES.items():
        for target, _ in _imports(module, path):
            # An import of a.b.c depends on a.b.c and runs a and a.b first.
            parts = target.split(".")
            for i in range(1, len(parts) + 1):
                name = ".".join(parts[:i])
                if name in SOURCES and not (module == name or module.startswith(name + ".")):
                    graph[module].add(name)
    return graph


def test_sources_were_found():
    assert {"ddmr", "ddmr.cli", "ddmr.can.runner", "firmware_sim", "firmware_sim.emulator"} <= set(
        SOURCES
    )


@pytest.mark.parametrize("module", [m for m in SOURCES if m.startswith("ddmr")])
def test_ddmr_never_imports_firmware_sim(module):
    for target, line in _imports(module, SOURCES[module]):
        assert target.split(".")[0] != "firmware_sim", (
            f"{SOURCES[module].relative_to(ROOT)}:{line}: ddmr imports {target}"
        )


#: The driver registry names each driver's emulator, loaded only to emulate.
REGISTRY = "ddmr.can.drivers"


@pytest.mark.parametrize("module", [m for m in SOURCES if m.startswith("ddmr") and m != REGISTRY])
def test_ddmr_names_no_firmware_sim_module_to_import_by_name(module):
    """Nor by ``importlib`` with a string: commands come through entry points,
    emulators through the driver registry."""
    tree = ast.parse(SOURCES[module].read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            assert not node.value.startswith("firmware_sim"), (
                f"{SOURCES[module].relative_to(ROOT)}:{node.lineno}: names {node.value!r}"
            )


@pytest.mark.parametrize("module", [m for m in SOURCES if not m.startswith("ddmr")])
def test_private_modules_of_ddmr_stay_private(module):
    for target, line in _imports(module, SOURCES[module]):
        parts = target.split(".")
        assert not (parts[0] == "ddmr" and any(p.startswith("_") for p in parts[1:])), (
            f"{SOURCES[module].relative_to(ROOT)}:{line}: imports the private {target}"
        )


def test_no_import_cycles():
    graph = _graph()
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                cycles.append([*stack[stack.index(n) :], n])
            elif n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


#: The modules that speak to a drive only through the motor-driver seam.
NEUTRAL = (
    "ddmr.can.arming",
    "ddmr.can.axis",
    "ddmr.can.drivers",
    "ddmr.can.runner",
    "ddmr.can.supervision",
    "firmware_sim.drivers",
    "firmware_sim.emulator",
)

#: The driver registries' packages: one subpackage per vendor below each.
VENDOR_PARENTS = ("ddmr.can.drivers", "firmware_sim.drivers")


def _vendor(module: str) -> str | None:
    """The vendor package ``module`` belongs to, or None."""
    for parent in VENDOR_PARENTS:
        if module.startswith(parent + "."):
            return parent + "." + module[len(parent) + 1 :].split(".")[0]
    return None


def test_vendor_packages_were_found():
    assert "ddmr.can.drivers.odrive" in SOURCES and "firmware_sim.drivers.odrive" in SOURCES
    assert all(m in SOURCES for m in NEUTRAL)


@pytest.mark.parametrize("module", NEUTRAL)
def test_neutral_layers_import_no_vendor(module):
    """Followed through every module imported, lazily or not: a vendor reached
    through a helper is as much a dependency as one imported directly.
    Command modules (``*.cli``) are not followed: they may name a default
    vendor, and the neutral layers only import them for argument parsing."""
    graph = _graph()
    seen: dict[str, str] = {}
    todo = [module]
    while todo:
        m = todo.pop()
        for n in graph[m]:
            if n not in seen and n != module:
                seen[n] = m
                if not (n == "ddmr.cli" or n.endswith(".cli") or _vendor(n)):
                    todo.append(n)
    leaks = sorted(n for n in seen if _vendor(n))
    assert not leaks, "; ".join(f"{module} reaches {n} (imported by {seen[n]})" for n in leaks)


@pytest.mark.parametrize("module", [m for m in NEUTRAL if m not in VENDOR_PARENTS])
def test_neutral_layers_name_no_vendor_module(module):
    """Nor by a module name in a string: only the registries map a name to a vendor's module."""
    tree = ast.parse(SOURCES[module].read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            assert not _vendor(node.value.split(":")[0]), (
                f"{SOURCES[module].relative_to(ROOT)}:{node.lineno}: names {node.value!r}"
            )
