"""Cost of one gain update: design_lqr on an 8-state / 4-input system.

    .venv/bin/python -m bench.lqr_gain_update [--repeats N]

Paper-scale weights (Modi et al. 1993, sec. 4: Q = 1e10 / 1e5 / 1, R = 1e-5), h = 1, on a
gyroscopic plant shaped like the offset-free elevator (one divergent mode). Prints microseconds
per update, best of several batches, with and without the Newton refinement path.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from tether_control.lqr import design_lqr, diagonal_weights


def plant(seed: int = 0):
    rng = np.random.default_rng(seed)
    n = 4
    L = rng.normal(size=(n, n))
    Mi = np.linalg.inv(L @ L.T + n * np.eye(n))
    G = rng.normal(size=(n, n))
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-Mi @ np.diag([3.0, 28.0, 700.0, -700.0]), -Mi @ (G - G.T)]])
    B = np.vstack([np.zeros((n, 4)), Mi @ rng.normal(size=(n, 4))])
    return A, B


def us_per_update(A, B, Q, R, h, repeats: int, batches: int = 5) -> float:
    best = float("inf")
    for _ in range(batches):
        t = time.perf_counter()
        for _ in range(repeats):
            design_lqr(A, B, Q, R, h)
        best = min(best, (time.perf_counter() - t) / repeats)
    return best * 1e6


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=500)
    args = ap.parse_args(argv)
    A, B = plant()
    out = {}
    for label, r in (("R=1e-5", 1e-5), ("R=1e-10 (refined)", 1e-10)):
        Q, R = diagonal_weights([1e10] * 3 + [1.0] + [1e5] * 3 + [1.0], [r] * 4)
        d = design_lqr(A, B, Q, R, 1.0)
        out[label] = us_per_update(A, B, Q, R, 1.0, args.repeats)
        print(f"design_lqr 8x4, {label:18s}: {out[label]:8.1f} us/update "
              f"(residual {d.riccati_residual_rel:.1e})")
    return out


if __name__ == "__main__":
    main()
