"""The style checks of the workspace, run by `make test`: ruff over every Python file (ruff.toml) and
clang-format over every C++ file of the packages (.clang-format). Both tools come from scripts/setup
(ruff in the venv, clang-format from Debian). A failure lists the files and how to fix them."""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SKIP_DIRS = {"build", "devel", "out", ".venv", "logs", ".git", "__pycache__"}
PYTHON_SHEBANG = re.compile(rb"^#!\s*/usr/bin/(env\s+)?python3")


def tree_files(suffixes: tuple[str, ...]) -> list[Path]:
    """Files under src/, scripts/ and test/ with these suffixes, outside build output."""
    out = []
    for top in ("src", "scripts", "test"):
        for p in (ROOT / top).rglob("*"):
            if p.is_file() and p.suffix in suffixes and not SKIP_DIRS & set(p.relative_to(ROOT).parts):
                out.append(p)
    return sorted(out)


def python_scripts() -> list[Path]:
    """Executables without a .py suffix whose shebang is python3 (ruff finds only *.py by itself)."""
    out = []
    for top in ("src", "scripts", "test"):
        for p in (ROOT / top).rglob("*"):
            if p.is_file() and not p.suffix and not SKIP_DIRS & set(p.relative_to(ROOT).parts):
                with open(p, "rb") as f:
                    if PYTHON_SHEBANG.match(f.readline()):
                        out.append(p)
    return sorted(out)


def tool(name: str, venv: bool = False) -> str:
    path = ROOT / ".venv" / "bin" / name if venv else shutil.which(name)
    if not path or not Path(path).exists():
        pytest.fail(f"{name} is not installed: run scripts/setup (it installs {name})")
    return str(path)


def test_python_passes_ruff():
    scripts = python_scripts()
    assert scripts, "no python scripts found: the shebang scan is broken"
    r = subprocess.run([tool("ruff", venv=True), "check", "--output-format", "concise", "--no-cache", ".",
                        *map(str, scripts)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, f"ruff found problems (fix them, or `ruff check --fix`):\n{r.stdout}{r.stderr}"


def test_cpp_passes_clang_format():
    files = tree_files((".cpp", ".h", ".hpp"))
    assert len(files) > 20, "no C++ files found: the scan is broken"
    bad = []
    for f in files:
        r = subprocess.run([tool("clang-format"), "--style=file", "--dry-run", "--Werror", str(f)],
                           cwd=ROOT, capture_output=True, text=True)
        if r.returncode != 0:
            bad.append(str(f.relative_to(ROOT)))
    assert not bad, ("not formatted as .clang-format says (run `clang-format -i` on them):\n  " + "\n  ".join(bad))
