"""Test-wide settings: no progress bars, fixed hashing, single-threaded BLAS, pinned CPU kernels.

The same variables reach the notebook kernels that nbval starts, since they inherit this
process's environment; so a notebook under test computes exactly what `make execute` stored.
"""

import os

import matplotlib

# The test process draws off-screen whether or not a display is present.
matplotlib.use("Agg")

# Plotting: notebook kernels use ipykernel's inline backend (figures stored as PNG); the test
# process itself uses Agg (above). MPLBACKEND is left alone: the kernels inherit this
# environment, and set to Agg it would stop them from producing figures at all.
os.environ["TQDM_DISABLE"] = "1"
os.environ.setdefault("PYTHONHASHSEED", "0")
# One BLAS thread per worker: pytest-xdist runs two workers on two cores, and single-threaded
# reductions give bit-identical floating point sums run after run.
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")
# The libraries' CPU kernels pinned at AVX2 level (recoglib/numerics.py), so that the notebook
# kernels compute what was stored on any x86-64 machine; `make test` sets them before this process
# starts, which a plain `pytest` run cannot do for its own (already loaded) numpy.
from recoglib.numerics import pinned_environment  # noqa: E402

for var, value in pinned_environment().items():
    os.environ.setdefault(var, value)
