"""Suite-wide set-up: under pytest-xdist each worker runs in ROS domains of its own.

`make test` gives the session one private ROS_DOMAIN_ID (the runs that take the environment's
domain use it); with n workers, worker k moves it to the id = k (mod n) next to it, the same
rule tests/ros_helpers.domain_in applies to the per-test domains (their bases are even), so two
tests running at once on different workers never share a domain.
"""

import os

_WORKERS = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1") or 1)
_WORKER = os.environ.get("PYTEST_XDIST_WORKER", "")
if _WORKERS > 1 and _WORKER.startswith("gw") and os.environ.get("ROS_DOMAIN_ID", "").isdigit():
    _base = int(os.environ["ROS_DOMAIN_ID"])
    _domain = _base - _base % _WORKERS + int(_WORKER[2:]) % _WORKERS
    if _domain > 232:  # the highest id DDS allows for a participant on this platform
        _domain -= _WORKERS
    os.environ["ROS_DOMAIN_ID"] = str(_domain)
