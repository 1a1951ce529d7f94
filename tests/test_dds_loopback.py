"""The nodes' DDS sockets listen on loopback only (tether_base/dds_loopback.xml).

Discovery on LOCALHOST keeps participants from finding each other across the network, but
Fast DDS's built-in UDP transport binds its discovery and user ports on 0.0.0.0, where a
datagram from the network reaches them. With the project's profile those ports (the RTPS
ports of the domain: 7400 + 250 d .. + 249) are bound on 127.0.0.1.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from ros_helpers import domain_in  # noqa: E402

from tether_sim.ros_runner import ros_environment, stop_process  # noqa: E402

pytestmark = pytest.mark.ros

PROBE = "import rclpy, time; rclpy.init(); n = rclpy.create_node('loopback_probe'); time.sleep(20)"


def _udp_ports_of(pid: int) -> set[tuple[str, int]]:
    """(address, port) of the UDP sockets process `pid` holds (/proc, IPv4)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = set()
    for line in Path("/proc/net/udp").read_text().splitlines()[1:]:
        fields = line.split()
        if fields[9] in inodes:
            hex_addr, hex_port = fields[1].split(":")
            octets = [str(int(hex_addr[i:i + 2], 16)) for i in (6, 4, 2, 0)]
            found.add((".".join(octets), int(hex_port, 16)))
    return found


def _domain_below_ephemeral_ports(name: str) -> int:
    """A domain whose RTPS ports all lie below the kernel's ephemeral range: Fast DDS's send
    sockets are bound on 0.0.0.0 at an ephemeral port, which for a domain above about 100
    can fall inside the domain's 250 ports and look like an RTPS port on every address (seen
    in CI at domain 120: 0.0.0.0:37539)."""
    low_ephemeral = int(Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split()[0])
    domain = domain_in(80, name, 20)
    if 7400 + 250 * domain + 250 > low_ephemeral:
        pytest.skip(f"the ephemeral ports start at {low_ephemeral}: no domain of 80-99 is clear")
    return domain


def _rtps_ports(pid: int, domain: int) -> set[tuple[str, int]]:
    low = 7400 + 250 * domain
    return {(a, p) for a, p in _udp_ports_of(pid) if low <= p < low + 250}


@pytest.mark.parametrize("profile", ["project", "builtin"])
def test_rtps_ports_bind_loopback_with_the_project_profile(profile, request):
    domain = _domain_below_ephemeral_ports(request.node.nodeid + profile)
    base = {k: v for k, v in os.environ.items()
            if k not in ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE")}
    env, _ = ros_environment(domain, base=base)
    if profile == "builtin":  # what Fast DDS does on its own: the contrast that makes the test bite
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = os.devnull
    proc = subprocess.Popen([sys.executable, "-c", PROBE], env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        ports: set = set()
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline and len(ports) < 2:
            time.sleep(0.3)
            ports = _rtps_ports(proc.pid, domain)
        assert len(ports) >= 2, f"no RTPS ports of domain {domain} found: {_udp_ports_of(proc.pid)}"
        addresses = {a for a, _ in ports}
        if profile == "project":
            assert addresses == {"127.0.0.1"}, ports
        else:
            assert "0.0.0.0" in addresses, ports
    finally:
        stop_process(proc)
