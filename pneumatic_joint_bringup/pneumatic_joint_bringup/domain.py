"""A ROS domain of the tool's own: reserved on this machine and empty when it is taken.

A domain is reserved as ``domain_coordinator`` reserves one (a TCP port of its own per domain,
held while the domain is in use), so that every tool that uses either takes a domain nobody
else has reserved. But a process that reserved nothing (a node left over from a killed run, a
stack started by hand) can still be on that domain, and its traffic would mix into the run. So
a domain is taken only when no DDS participant of this machine is on it too: every
participant binds its unicast discovery port, ``7400 + 250 * domain + 10 + 2 * id`` (the DDS
standard's port mapping, which Fast DDS follows), on the loopback interface where this
project's profile binds them, so a port that cannot be bound is a participant there.
"""

from __future__ import annotations

import contextlib
import os
import socket
from collections.abc import Iterator

from domain_coordinator.impl import PORT_BASE as RESERVATION_PORT_BASE

#: The DDS standard's well-known port mapping: PB + DG * domain + d1 + PG * participant id.
PORT_BASE, DOMAIN_GAIN, DISCOVERY_UNICAST_OFFSET, PARTICIPANT_GAIN = 7400, 250, 10, 2
#: Participant ids looked at per domain (Fast DDS gives each new participant of a host the
#: lowest free id, so a domain's participants sit at the first ids).
PARTICIPANT_IDS = 120
#: Domains domain_coordinator hands out (1-100).
DOMAINS = range(1, 101)


def participant_ports(domain: int) -> list[int]:
    """The unicast discovery ports of ``domain`` that a participant of this machine holds."""
    taken = []
    for participant in range(PARTICIPANT_IDS):
        port = (PORT_BASE + DOMAIN_GAIN * domain + DISCOVERY_UNICAST_OFFSET
                + PARTICIPANT_GAIN * participant)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            try:
                probe.bind(("127.0.0.1", port))
            except OSError:
                taken.append(port)
    return taken


def _reserve() -> tuple[int, socket.socket]:
    """The first free domain of ``DOMAINS`` and the socket that reserves it.

    Free: not reserved (the socket binds domain_coordinator's port of it) and no participant on
    it.
    """
    for domain in DOMAINS:
        reservation = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            reservation.bind(("", RESERVATION_PORT_BASE + domain))
        except OSError:  # reserved by another tool
            reservation.close()
            continue
        if not participant_ports(domain):
            return domain, reservation
        reservation.close()
    raise RuntimeError("every ROS domain from 1 to 100 is reserved or has participants on this "
                       "machine")


@contextlib.contextmanager
def own_domain() -> Iterator[int]:
    """A ROS domain no other process on this machine uses, for the duration of the block.

    It is reserved (as domain_coordinator reserves) and had no participant when it was taken;
    an error of the block reaches the caller as it is. It is set in
    the environment that the node processes inherit; after the block the environment is as it
    was.
    """
    before = {key: os.environ.get(key)
              for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    domain, reservation = _reserve()
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    # tools/ros_env.sh sets the loopback-only Fast DDS profile (and SUBNET, so that
    # rmw_fastrtps keeps it); without it, at least stay on this machine.
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    try:
        yield domain  # an error of the block reaches the caller as it is
    finally:
        reservation.close()
        for key, value in before.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
