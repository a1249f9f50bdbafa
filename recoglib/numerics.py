"""The same floating point on every x86-64 machine: the environment that pins the libraries'
run-time choice of CPU kernels.

The chapters compare what they compute live with stored results and stored outputs, to the last
printed digit and often to ``rtol = 1e-9``. Several libraries choose their kernels when they
load, by what the CPU offers, and the kernels round differently:

- numpy dispatches some loops (``sin``, ``cos``, ``exp``, ``log``, ...) to AVX-512 code on a CPU
  that has it (its dispatch groups ``X86_V4``, ``AVX512_ICL``, ``AVX512_SPR``);
- OpenBLAS (bundled with numpy and with scipy, which scikit-learn uses) picks a GEMM kernel and
  its blocking per CPU model and cache size;
- OpenCV dispatches SIFT and image filters to AVX-512 (``AVX512-SKX``) and lets Intel IPP pick
  its own code path; Open3D links Intel MKL, which picks its path per CPU too.

A difference in the last bit of one sine is harmless by itself, but the rig amplifies it: a
contact in the physics engine, a point on the edge of a RANSAC inlier band or a voxel boundary
tips one way or the other, and a segmentation or a weighing changes visibly. Results stored on a
CPU with AVX-512 then fail on one without it, and the reverse (seen: 35 notebook cells failed
when the results of one machine were checked on another).

:data:`PINNED_ENV` caps every one of these choices at the AVX2 level (x86-64-v3), which every
machine the project targets has. The variables must be set before the libraries load, so they
are set by the environment, not by recoglib: ``make`` sets them for ``test``, ``execute``,
``reproduce``, ``lab`` and ``bench`` (the Makefile's ``PIN_ENV``), and ``conftest.py`` for the
notebook kernels of a plain ``pytest`` run. ``python -m recoglib.numerics`` prints them as
``NAME=value`` words for a shell; :func:`unpinned` names those missing from the current process.

``OPENCV_CPU_DISABLE`` is set only on a CPU with AVX-512 (:func:`pinned_environment`): OpenCV
prints a warning when asked to disable a feature the CPU lacks.
"""

from __future__ import annotations

import os
import shlex
from collections.abc import Mapping
from pathlib import Path

__all__ = ["PINNED_ENV", "cpu_flags", "pinned_environment", "unpinned"]

#: The variables that pin the kernels on every x86-64 CPU (see the module docstring).
PINNED_ENV: dict[str, str] = {
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
    "OPENBLAS_CORETYPE": "Haswell",
    "OPENBLAS_L2_SIZE": "256",
    "OPENCV_IPP": "avx2",
    "OPENCV_FOR_THREADS_NUM": "1",
    "MKL_CBWR": "AVX2",
}
#: Set in addition on a CPU with AVX-512.
AVX512_ENV: dict[str, str] = {"OPENCV_CPU_DISABLE": "AVX512-SKX"}


def cpu_flags(cpuinfo: str | Path = "/proc/cpuinfo") -> set[str]:
    """The CPU's feature flags as the kernel lists them (empty if ``cpuinfo`` cannot be read)."""
    try:
        text = Path(cpuinfo).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return set()
    flags: set[str] = set()
    for line in text.splitlines():
        if line.startswith("flags"):
            flags.update(line.partition(":")[2].split())
    return flags


def pinned_environment(flags: set[str] | None = None) -> dict[str, str]:
    """The variables to set on a CPU with ``flags`` (default: this machine's)."""
    flags = cpu_flags() if flags is None else flags
    return {**PINNED_ENV, **(AVX512_ENV if "avx512f" in flags else {})}


def unpinned(environ: Mapping[str, str] | None = None, flags: set[str] | None = None) -> dict[str, str]:
    """``name -> required value`` of the pinned variables that ``environ`` (default: this
    process's) lacks or sets otherwise."""
    environ = os.environ if environ is None else environ
    return {k: v for k, v in pinned_environment(flags).items() if environ.get(k) != v}


if __name__ == "__main__":
    print(" ".join(f"{k}={shlex.quote(v)}" for k, v in pinned_environment().items()))
