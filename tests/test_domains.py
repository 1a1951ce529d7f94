"""A runner that is not given a ROS_DOMAIN_ID claims one no other run holds (tether_sim.domains)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from tether_sim.domains import DOMAIN_RANGE, DomainsExhausted, claim_domain


def test_concurrent_claims_get_different_domains(tmp_path):
    with claim_domain(tmp_path) as first, claim_domain(tmp_path) as second:
        assert first != second
        assert first in DOMAIN_RANGE and second in DOMAIN_RANGE
    with claim_domain(tmp_path) as again:  # released at the end of the block
        assert again == first


def test_a_domain_held_by_another_process_is_skipped(tmp_path):
    with claim_domain(tmp_path) as mine:
        pass
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import fcntl, os, sys, time
        fd = os.open({str(tmp_path / f"domain-{mine}.lock")!r}, os.O_RDWR | os.O_CREAT)
        fcntl.flock(fd, fcntl.LOCK_EX)
        print("held", flush=True)
        time.sleep(30)
        """)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with claim_domain(tmp_path) as other:
            assert other != mine
    finally:
        holder.kill()
        holder.wait()
    with claim_domain(tmp_path) as after:  # the kernel dropped the dead holder's lock
        assert after == mine


def test_every_domain_held_is_a_clear_error(tmp_path):
    import contextlib

    with contextlib.ExitStack() as stack:
        for _ in DOMAIN_RANGE:
            stack.enter_context(claim_domain(tmp_path))
        with pytest.raises(DomainsExhausted, match="--domain-id"):
            with claim_domain(tmp_path):
                pass
