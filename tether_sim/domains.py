"""A ROS_DOMAIN_ID that no other run on this machine holds.

Two runs in one DDS domain see each other's topics, and an id derived from the pid alone can be
another runner's too. A runner that is not given a domain therefore claims one: an exclusive,
non-blocking lock (flock) on `<lock dir>/domain-<id>.lock` for each candidate id in 1..232 (Fast DDS
accepts 0-232; 0 is left to a ROS system next door), starting at a pid-derived offset so concurrent
runners rarely try the same ids first. The lock is the kernel's: it goes with the process, so a
killed runner never leaves a domain taken.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import tempfile
from pathlib import Path
from typing import Iterator, Sequence

__all__ = ["claim_domain", "check_domain_id", "DOMAIN_RANGE", "MAX_DOMAIN_ID",
           "DomainsExhausted", "lock_dir"]

MAX_DOMAIN_ID = 232  # the highest id Fast DDS accepts (its ports are computed from it)
DOMAIN_RANGE = range(1, MAX_DOMAIN_ID + 1)


def check_domain_id(value, source: str) -> int:
    """`value` as a domain id, or a ParameterError naming `source` (--domain-id, ROS_DOMAIN_ID)
    before anything starts: DDS itself says only that it cannot create its participant."""
    from tether_base.errors import ParameterError

    try:
        domain = int(str(value).strip())
    except ValueError:
        raise ParameterError(source, value, f"an integer in [0, {MAX_DOMAIN_ID}]") from None
    if not 0 <= domain <= MAX_DOMAIN_ID:
        raise ParameterError(source, value, f"an integer in [0, {MAX_DOMAIN_ID}]")
    return domain


class DomainsExhausted(RuntimeError):
    """Every domain id is held by another run on this machine."""


def lock_dir() -> Path:
    """Where the locks live: TETHERSIM_DOMAIN_LOCK_DIR, else <tmp>/tethersim-domains."""
    path = Path(os.environ.get("TETHERSIM_DOMAIN_LOCK_DIR")
                or Path(tempfile.gettempdir()) / "tethersim-domains")
    path.mkdir(parents=True, exist_ok=True)
    return path


@contextlib.contextmanager
def claim_domain(directory: Path | None = None,
                 ids: Sequence[int] = DOMAIN_RANGE) -> Iterator[int]:
    """Hold a free domain id of `ids` for the duration of the block; yields it."""
    directory = lock_dir() if directory is None else Path(directory)
    ids = list(ids)
    start = os.getpid() % len(ids)
    for domain in ids[start:] + ids[:start]:
        fd = os.open(directory / f"domain-{domain}.lock", os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())  # for people: who holds it
            yield domain
        finally:
            os.close(fd)  # releases the lock
        return
    raise DomainsExhausted(f"all ROS domain ids {min(ids)}-{max(ids)} are held by other runs "
                           f"(locks in {directory}); pass --domain-id")
