"""Writing result files so that a reader never finds one half written."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

_UMASK = os.umask(0o022)
os.umask(_UMASK)
"""The process's file-creation mask, read once (reading it means setting it)."""


def write_atomically(files: dict[Path, bytes]) -> None:
    """Write every file to a temporary name in its folder, then rename them all into place: a
    killed process leaves the old files or the new ones, never a partial one."""
    staged = []
    try:
        for path, data in files.items():
            handle, temp = tempfile.mkstemp(prefix=f".{Path(path).name}.", dir=Path(path).parent)
            staged.append((temp, path))
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
            os.chmod(temp, 0o666 & ~_UMASK)  # as open() would make it, not mkstemp's 0600
        for temp, path in staged:
            os.replace(temp, path)
    finally:
        for temp, _ in staged:
            if os.path.exists(temp):
                os.unlink(temp)
