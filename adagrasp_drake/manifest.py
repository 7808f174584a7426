"""What ran a trial or a campaign: code, libraries and machine, recorded with every result.

:func:`run_manifest` names the package version, the git commit (and whether the checkout had
uncommitted changes) when the package is imported from a checkout, the versions of Python,
Drake, NumPy and SciPy, the platform, the CPU model and count, and the floating-point paths that
make another x86-64 CPU round differently (NumPy's dispatched SIMD extensions, OpenBLAS's kernel
set). Together with a scenario's or campaign's identity (:mod:`adagrasp_drake.sim.identity`) it says
whether two numbers may be compared.
"""

from __future__ import annotations

import os
import platform
import subprocess
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import adagrasp_drake

LIBRARIES = ("drake", "numpy", "scipy")


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo, else what the platform module knows."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
            for line in cpuinfo:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def numpy_simd() -> dict[str, list[str]]:
    """NumPy's compiled ``baseline`` SIMD extensions and the ``dispatched`` ones in use here
    (those this CPU has, less any that ``NPY_DISABLE_CPU_FEATURES`` switched off)."""
    from numpy._core._multiarray_umath import (
        __cpu_baseline__, __cpu_dispatch__, __cpu_features__)

    return {"baseline": list(__cpu_baseline__),
            "dispatched": [name for name in __cpu_dispatch__ if __cpu_features__.get(name)]}


def openblas_kernels() -> str | None:
    """The OpenBLAS kernel set NumPy's BLAS chose for this CPU (None without threadpoolctl)."""
    import numpy  # noqa: F401  (loads the BLAS that threadpoolctl inspects)

    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return None
    for library in threadpool_info():
        if library.get("internal_api") == "openblas":
            return str(library.get("architecture"))
    return None


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(["git", *args], cwd=Path(adagrasp_drake.__file__).parent,
                              capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


@lru_cache(maxsize=None)
def git_state() -> dict | None:
    """``{"commit", "dirty"}`` of the checkout the package is imported from, or None when it is
    installed (no work tree holds it). ``dirty``: tracked files differ from the commit."""
    top = _git("rev-parse", "--show-toplevel")
    package = Path(adagrasp_drake.__file__).resolve().parent
    if top is None or package.parent != Path(top).resolve():
        return None
    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--untracked-files=no")
    if commit is None or status is None:
        return None
    return {"commit": commit, "dirty": bool(status)}


def _version(name: str) -> str | None:
    try:
        return version(name)
    except PackageNotFoundError:
        return None


@lru_cache(maxsize=None)
def _machine() -> dict:
    return {
        "package": {"name": "adagrasp-drake", "version": adagrasp_drake.__version__},
        "git": git_state(),
        "python": platform.python_version(),
        **{name: _version(name) for name in LIBRARIES},
        "platform": platform.platform(),
        "cpu": {"model": cpu_model(), "count": os.cpu_count()},
        "numpy_simd": numpy_simd()["dispatched"],
        "openblas_kernels": openblas_kernels(),
    }


def run_manifest(identity: dict | None = None) -> dict:
    """The manifest of a run in this process (JSON-safe), with ``identity`` (what shaped the
    trial or campaign) when given. The machine part is read once per process."""
    manifest = {**_machine()}
    manifest["git"] = None if manifest["git"] is None else dict(manifest["git"])
    if identity is not None:
        manifest["identity"] = identity
    return manifest


def describe(manifest: dict) -> list[str]:
    """A manifest as a few lines of text (what ``adagrasp report`` prints)."""
    git = manifest.get("git")
    code = f"adagrasp-drake {manifest['package']['version']}"
    if git:
        code += f", commit {git['commit'][:12]}" + (" with uncommitted changes" if git["dirty"]
                                                    else "")
    cpu = manifest.get("cpu", {})
    lines = [code,
             f"python {manifest.get('python')}, " + ", ".join(
                 f"{name} {manifest.get(name)}" for name in LIBRARIES),
             f"{manifest.get('platform')}; {cpu.get('model')} x {cpu.get('count')}; numpy simd "
             f"{' '.join(manifest.get('numpy_simd') or []) or '-'}, openblas "
             f"{manifest.get('openblas_kernels') or '-'}"]
    execution = manifest.get("execution")
    if execution:
        lines.append(f"{execution.get('backend')} backend, "
                     f"{execution.get('workers') or '?'} workers"
                     + (f": `{execution['command']}`" if execution.get("command") else ""))
    identity = manifest.get("identity")
    if identity:
        lines.append("identity " + identity.get("digest", "?") + " (" + ", ".join(
            f"{name} {value}" for name, value in identity.items() if name != "digest") + ")")
    return lines
