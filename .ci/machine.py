"""What machine the tests ran on, and the environment that narrows its floating-point paths.

`python .ci/machine.py` prints the CPU model and count, NumPy's SIMD extensions (baseline and the
ones its runtime dispatch uses here), the OpenBLAS kernel set chosen for this CPU, and the versions
of Python, Drake, NumPy and SciPy (`adagrasp_drake.manifest`, which every trial result records);
with `--constraints constraints.txt`, the packages installed at another version than it pins.

`python .ci/machine.py --narrowed-env` prints shell assignments that make NumPy and OpenBLAS take
other code paths on this same CPU: `NPY_DISABLE_CPU_FEATURES` switches off every SIMD extension
NumPy dispatches to at run time (it falls back to its compiled baseline), and `OPENBLAS_CORETYPE`
picks the next narrower OpenBLAS kernel set (AVX-512 -> Haswell's AVX2 kernels, AVX2 -> Sandy
Bridge's AVX kernels, AVX -> Nehalem's SSE kernels). A narrower set is always safe to run; a wider
one dies with an illegal instruction. These are the places where the same Python code rounds
differently on another x86-64 CPU: a test of ours passed with OpenBLAS's SkylakeX kernels and
failed with its Haswell ones, through the `ddot` under `np.linalg.norm`. (Drake's own pose
compositions also dispatch on the CPU at run time, through Highway; no switch narrows those.)
"""

from __future__ import annotations

import argparse
import os
import sys

from adagrasp_drake.manifest import describe, numpy_simd, openblas_kernels, run_manifest

_NARROWER_KERNELS = {
    "sapphirerapids": "Haswell",
    "cooperlake": "Haswell",
    "skylakex": "Haswell",
    "zen": "Sandybridge",
    "haswell": "Sandybridge",
    "sandybridge": "Nehalem",
}
"""OpenBLAS kernel sets (as threadpoolctl names them) -> the next narrower one."""


def narrowed_env() -> dict[str, str]:
    """Environment variables that send NumPy and OpenBLAS down narrower paths on this CPU."""
    env = {}
    dispatched = numpy_simd()["dispatched"]
    if dispatched:
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(dispatched)
    kernels = _NARROWER_KERNELS.get((openblas_kernels() or "").lower())
    if kernels:
        env["OPENBLAS_CORETYPE"] = kernels
    return env


def constraint_differences(path: str) -> list[str]:
    """The packages of the constraints file ``path`` installed at another version, or not."""
    from importlib.metadata import PackageNotFoundError, version

    differences = []
    with open(path, encoding="utf-8") as lines:
        for line in lines:
            name, _, pinned = line.split("#")[0].strip().partition("==")
            if not pinned:
                continue
            try:
                installed = version(name)
            except PackageNotFoundError:
                installed = "not installed"
            if installed != pinned:
                differences.append(f"{name}: {installed} (constraints: {pinned})")
    return differences


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--narrowed-env", action="store_true",
                        help="print export lines that narrow NumPy's and OpenBLAS's paths")
    parser.add_argument("--constraints", metavar="FILE",
                        help="also list the packages installed at another version than FILE pins")
    args = parser.parse_args(argv)
    if args.narrowed_env:
        for name, value in narrowed_env().items():
            print(f"export {name}='{value}'")
        return 0
    print("\n".join(describe(run_manifest())))
    if args.constraints:
        differences = constraint_differences(args.constraints)
        print(f"installed versions differ from {args.constraints}: " + "; ".join(differences)
              if differences else f"installed versions match {args.constraints}")
    print(f"NPY_DISABLE_CPU_FEATURES={os.environ.get('NPY_DISABLE_CPU_FEATURES', '')!r} "
          f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '')!r}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
