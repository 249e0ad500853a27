"""The layering rules of CONTRIBUTING.md: import-linter's contracts in pyproject.toml.

``lint-imports`` reads ``[tool.importlinter]`` and checks every import of
``ddmr`` and ``firmware_sim`` in this source tree, those inside functions
too (a lazy import hides a dependency, it does not remove it). It runs in a
child whose ``sys.path`` starts with the source tree, so that it reads these
files and not the installed wheel's.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_import_contracts_are_kept() -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "python"), str(ROOT)])}
    code = (
        "import sys; from importlinter.cli import lint_imports; "
        "sys.exit(lint_imports(no_cache=True, no_logo=True))"
    )
    r = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "0 broken" in r.stdout


def test_nothing_outside_ddmr_imports_the_compiled_core() -> None:
    """``ddmr._core`` is an extension module, which import-linter cannot see."""
    for path in sorted((ROOT / "firmware_sim").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            assert not any(n == "ddmr._core" or n.startswith("ddmr._core.") for n in names), (
                f"{path.relative_to(ROOT)}:{node.lineno}: imports ddmr._core"
            )
