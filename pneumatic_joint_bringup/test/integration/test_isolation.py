"""The stack's middleware stays on this machine and off shared memory (the Fast DDS profile
``pneumatic_joint_bringup/config/fastdds_loopback.xml``).

A plant process that the test talks to over DDS is looked at through the kernel: every socket
it holds is bound to the loopback address (or to the discovery multicast group, joined on the
loopback interface), none to every interface or to another address of this host; it has no
TCP socket and no Fast DDS shared-memory file open, and its receiving sockets have the
profile's large buffers. The states it publishes reach the test process, so those sockets are
the ones that carry the traffic.
"""

from __future__ import annotations

import ipaddress
import re
import socket
import struct
import subprocess
from pathlib import Path

import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy

from pneumatic_joint_msgs.msg import PlantState
from ros_harness import fastdds_shm_files, open_files

pytestmark = pytest.mark.integration
LOOPBACK = ipaddress.ip_address("127.0.0.1")
DISCOVERY_GROUP = ipaddress.ip_address("239.255.0.1")  # Fast DDS's default SPDP multicast


def bound_addresses(pid: int, table: str) -> list[tuple[ipaddress.IPv4Address | str, int]]:
    """(local address, port) of the process' sockets in /proc/<pid>/net/<table> (udp, tcp, ...)."""
    mine = {int(f[len("socket:["):-1]) for f in open_files(pid) if f.startswith("socket:[")}
    rows = []
    lines = Path(f"/proc/{pid}/net/{table}").read_text().splitlines()[1:]
    for line in lines:
        fields = line.split()
        local, inode = fields[1], int(fields[9])
        if inode not in mine:
            continue
        address, port = local.split(":")
        if len(address) == 8:  # IPv4, in host byte order
            ip = ipaddress.ip_address(socket.inet_ntoa(struct.pack("<I", int(address, 16))))
        else:
            ip = f"IPv6 {address}"
        rows.append((ip, int(port, 16)))
    return rows


def receive_buffers(pid: int) -> list[int]:
    """The receive buffer sizes (bytes, as the kernel reports them) of the process' UDP sockets
    (iproute2's ``ss``)."""
    out = subprocess.run(["ss", "-uanpmH"], capture_output=True, text=True, check=True).stdout
    sizes, owner = [], False
    for line in out.splitlines():
        if not line.startswith("\t") and not line.startswith(" "):
            owner = f"pid={pid}," in line
            continue
        match = re.search(r"skmem:\(r\d+,rb(\d+),", line)
        if owner and match:
            sizes.append(int(match.group(1)))
    return sizes


def test_a_node_talks_over_loopback_udp_only(launch, probe):
    plant = launch("pneumatic_joint_sim", "plant", params={"mode": "realtime"})
    seen: list[PlantState] = []
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    sub = probe.node.create_subscription(PlantState, "plant_state", seen.append, qos)
    probe.spin_until(lambda: len(seen) >= 100, 20.0, "100 states from the plant process")
    probe.node.destroy_subscription(sub)

    udp = bound_addresses(plant.pid, "udp")
    print(f"\nplant's UDP sockets: {sorted((str(a), p) for a, p in udp)}")
    assert udp, "the plant has no UDP socket"
    assert all(address in (LOOPBACK, DISCOVERY_GROUP) for address, _ in udp), udp
    assert any(address == LOOPBACK for address, _ in udp)
    for table in ("udp6", "tcp", "tcp6"):
        assert not bound_addresses(plant.pid, table), table
    shm = fastdds_shm_files(plant.pid)
    assert not shm, sorted(shm)
    # The profile's 4 MiB receive buffers (the kernel reports twice what was set, capped by
    # net.core.rmem_max): on the sockets that receive the middleware's traffic.
    rmem_max = int(Path("/proc/sys/net/core/rmem_max").read_text())
    buffers = receive_buffers(plant.pid)
    print(f"receive buffers: {sorted(buffers)}")
    assert sum(b >= 2 * min(4 * 2**20, rmem_max) for b in buffers) >= 3, buffers
    assert plant.stop() == 0, plant.output()
