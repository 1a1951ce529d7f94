"""One BLAS/OpenMP thread per node process, unless the user set otherwise.

The nodes' matrices are tiny (8 x 8 Riccati designs), and several processes each running a
spinning OpenBLAS pool on two cores starve one another (a chain of controller nodes' rate with
and without it: docs/benchmarks.md). Must run before numpy is imported, so this module imports
nothing heavy.
"""

import os

SINGLE_THREADED_MATH = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def limit_math_threads(env=None) -> None:
    """Set the thread-count variables in `env` (default: this process's) where they are unset."""
    env = os.environ if env is None else env
    for name, value in SINGLE_THREADED_MATH.items():
        env.setdefault(name, value)
