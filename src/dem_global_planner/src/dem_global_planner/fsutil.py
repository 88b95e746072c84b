"""Atomic output directories: write into a temporary sibling, rename into place when complete."""
from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Optional

from .errors import OutputError


def check_output_dir(out: Path, marker: Optional[str]) -> None:
    """out may be absent, empty, or hold a previous output (marker file present), which is replaced."""
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out} exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not (marker and (out / marker).is_file()):
        raise OutputError(f"--out {out} exists and holds other files (no {marker}); "
                          "give a new or empty directory")


@contextmanager
def atomic_output_dir(out: str | Path, marker: Optional[str] = None) -> Iterator[Path]:
    """Yield a temporary directory next to out; on success it replaces out, on error it is removed."""
    out = Path(out).absolute()
    check_output_dir(out, marker)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    except OSError as exc:
        raise OutputError(f"cannot create the output next to {out}: {exc}") from None
    try:
        yield tmp
        os.chmod(tmp, 0o755)
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
            os.rename(out, old / "d")
        os.rename(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def sha256_of(path: str | Path, chunk: int = 1 << 20) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(chunk), b""):
            digest.update(block)
    return digest.hexdigest()
