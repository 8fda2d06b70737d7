"""Two hosts on this machine: two network namespaces joined by a veth pair.

Each namespace has its own loopback and one end of the pair, with an address of the benchmark
range 198.18.0.0/15 (never routed anywhere): traffic between them crosses a real network
interface, and no other host is reached. Everything is removed afterwards. Made with ``ip``
(iproute2) as root; where that is not possible the test is skipped with the reason.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass

import pytest

ADDRESSES = ("198.18.0.1", "198.18.0.2")


@dataclass(frozen=True)
class Host:
    """One namespace: its name (``ip netns``), its interface and its address."""

    netns: str
    interface: str
    address: str


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True)


def unavailable() -> str | None:
    """Why two namespaces cannot be made here, or None."""
    if shutil.which("ip") is None:
        return "no iproute2 (ip) on this machine"
    if os.geteuid() != 0:
        return "network namespaces need root"
    probe = f"pjprobe{os.getpid()}"
    try:
        _ip("netns", "add", probe)
    except subprocess.CalledProcessError as exc:
        return f"ip netns add failed: {exc.stderr.strip()}"
    _ip("netns", "del", probe)
    return None


@contextlib.contextmanager
def two_hosts() -> Iterator[tuple[Host, Host]]:
    """Two namespaces joined by a veth pair, up, with multicast routed over the pair."""
    reason = unavailable()
    if reason is not None:
        pytest.skip(reason)
    tag = f"pj{os.getpid() % 100000}"
    hosts = tuple(Host(f"{tag}{side}", f"{tag}{side}", address)
                  for side, address in zip("ab", ADDRESSES, strict=True))
    made = []
    try:
        for host in hosts:
            _ip("netns", "add", host.netns)
            made.append(host.netns)
        a, b = hosts
        _ip("link", "add", a.interface, "netns", a.netns, "type", "veth",
            "peer", "name", b.interface, "netns", b.netns)
        for host in hosts:
            run = ("-n", host.netns)
            _ip(*run, "addr", "add", f"{host.address}/30", "dev", host.interface)
            _ip(*run, "link", "set", host.interface, "up")
            _ip(*run, "link", "set", "lo", "up")
            # DDS discovery is multicast: send it over the pair.
            _ip(*run, "route", "add", "224.0.0.0/4", "dev", host.interface)
        yield hosts
    finally:
        for netns in made:  # deleting a namespace deletes its end of the pair, and so the pair
            with contextlib.suppress(subprocess.CalledProcessError):
                _ip("netns", "del", netns)
