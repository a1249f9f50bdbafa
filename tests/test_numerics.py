"""recoglib.numerics: the pinned CPU kernels, the Makefile's copy of them, and the environment the
tests and notebook kernels run in."""

import os
import shlex
import subprocess
import sys
from pathlib import Path

from recoglib.numerics import AVX512_ENV, PINNED_ENV, cpu_flags, pinned_environment, unpinned

ROOT = Path(__file__).resolve().parents[1]


def _makefile_pins() -> dict[str, str]:
    text = ROOT.joinpath("Makefile").read_text().replace("\\\n", " ")
    line = next(x for x in text.splitlines() if x.startswith("PIN_ENV :="))
    words = shlex.split(line.partition(":=")[2].replace("$(if $(AVX512),", "").replace(")", " "))
    return dict(w.split("=", 1) for w in words)


def test_the_makefile_pins_what_recoglib_numerics_lists():
    assert _makefile_pins() == {**PINNED_ENV, **AVX512_ENV}


def test_opencv_is_told_to_skip_avx512_only_on_a_cpu_that_has_it():
    assert pinned_environment({"avx2", "fma"}) == PINNED_ENV
    assert pinned_environment({"avx2", "avx512f"})["OPENCV_CPU_DISABLE"] == "AVX512-SKX"
    assert unpinned(dict(PINNED_ENV), {"avx2"}) == {}
    assert unpinned({**PINNED_ENV, "OPENBLAS_CORETYPE": "SkylakeX"}, {"avx2"}) == {"OPENBLAS_CORETYPE": "Haswell"}


def test_cpu_flags_reads_the_flags_line(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx2 fma\nbugs\t: none\n")
    assert cpu_flags(info) == {"fpu", "sse2", "avx2", "fma"}
    assert cpu_flags(tmp_path / "missing") == set()


def test_notebook_kernels_inherit_the_pins():
    """conftest.py sets the pins in this process's environment, which nbval's kernels inherit."""
    assert unpinned() == {}
    out = subprocess.run(
        [sys.executable, "-c", "import numpy; print(numpy.show_runtime())"],
        capture_output=True,
        text=True,
        env=dict(os.environ),
        check=True,
    ).stdout
    assert "X86_V4" not in out.split("'found'")[1].split("]")[0]


def test_the_module_prints_shell_words():
    out = subprocess.run(
        [sys.executable, "-m", "recoglib.numerics"], capture_output=True, text=True, check=True, cwd=ROOT
    ).stdout
    assert dict(w.split("=", 1) for w in shlex.split(out)) == pinned_environment()
