"""The controller nodes (one BLAS thread per process, also under `ros2 run`: see
tether_base.threads; it must act before numpy loads)."""

from tether_base.threads import limit_math_threads as _limit_math_threads

_limit_math_threads()
