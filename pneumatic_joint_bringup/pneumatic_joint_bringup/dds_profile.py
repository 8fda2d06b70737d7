"""A Fast DDS profile for a stack that spans hosts: the loopback profile on a named interface.

The stack's default profile (``config/fastdds_loopback.xml``) keeps every socket on 127.0.0.1.
A lab that runs the controller next to the valves and the ILC, the recorder and the live view on
another machine needs the nodes on a network interface instead. This renders the same profile
(UDPv4 only, no shared memory, the same buffers and heartbeat) with the sockets bound to the
interface's address alone, not to loopback as well: a peer on another host must never be sent
a loopback locator. Discovery is multicast on that interface; where the network carries no
multicast, ``--peer`` names the other hosts (Fast DDS's initial peers, unicast discovery).

    python -m pneumatic_joint_bringup.dds_profile --interface eth0 -o fastdds_eth0.xml
    export FASTRTPS_DEFAULT_PROFILES_FILE=$PWD/fastdds_eth0.xml   # on each host, its own file

Keep ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (tools/ros_env.sh sets it), so that rmw_fastrtps
leaves the transports to the profile, and the same ``ROS_DOMAIN_ID`` and key file on every host.
"""

from __future__ import annotations

import argparse
import fcntl
import ipaddress
import socket
import struct
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from pneumatic_joint_runtime.package_files import package_directory

NAMESPACE = "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"
#: The ioctl that reads an interface's IPv4 address (Linux).
_SIOCGIFADDR = 0x8915


def loopback_profile() -> Path:
    """The stack's default profile, where the bringup package is installed."""
    return package_directory("pneumatic_joint_bringup") / "config" / "fastdds_loopback.xml"


def interface_address(interface: str) -> str:
    """The IPv4 address of the network interface ``interface`` (e.g. ``eth0``).

    Raises:
        ValueError: the interface does not exist or has no IPv4 address.
    """
    if not interface or len(interface.encode()) > 15:
        raise ValueError(f"not an interface name: {interface!r}")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            answer = fcntl.ioctl(probe.fileno(), _SIOCGIFADDR,
                                 struct.pack("256s", interface.encode()))
        except OSError as exc:
            raise ValueError(f"interface {interface!r} has no IPv4 address ({exc.strerror})") \
                from None
    return socket.inet_ntoa(answer[20:24])


def render(address: str, peers: list[str] = ()) -> str:
    """The loopback profile with its sockets on ``address`` and ``peers`` as initial peers.

    Raises:
        ValueError: ``address`` or a peer is not an IPv4 address, or ``address`` is loopback.
    """
    for value in (address, *peers):
        ipaddress.IPv4Address(value)  # ValueError naming it
    if ipaddress.IPv4Address(address).is_loopback:
        raise ValueError(f"{address} is loopback: the default profile is for one host")
    ET.register_namespace("", NAMESPACE)
    tree = ET.parse(loopback_profile())
    ns = {"p": NAMESPACE}
    allowed = tree.find(".//p:transport_descriptor/p:interfaceWhiteList", ns)
    for entry in list(allowed):
        allowed.remove(entry)
    ET.SubElement(allowed, f"{{{NAMESPACE}}}address").text = address
    tree.find(".//p:transport_descriptor/p:transport_id", ns).text = "udp_interface"
    tree.find(".//p:participant", ns).set("profile_name", "pneumatic_joint_interface")
    rtps = tree.find(".//p:participant/p:rtps", ns)
    rtps.find("p:userTransports/p:transport_id", ns).text = "udp_interface"
    if peers:
        builtin = ET.SubElement(rtps, f"{{{NAMESPACE}}}builtin")
        initial = ET.SubElement(builtin, f"{{{NAMESPACE}}}initialPeersList")
        for peer in (address, *peers):  # its own address too: the other nodes of this host
            locator = ET.SubElement(initial, f"{{{NAMESPACE}}}locator")
            udp = ET.SubElement(locator, f"{{{NAMESPACE}}}udpv4")
            ET.SubElement(udp, f"{{{NAMESPACE}}}address").text = peer
    ET.indent(tree)
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n'
            f"<!-- Rendered by pneumatic_joint_bringup.dds_profile for {address}: the stack's "
            "loopback profile on that interface. -->\n"
            + ET.tostring(tree.getroot(), encoding="unicode") + "\n")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="dds_profile", description=__doc__.split("\n")[0])
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--interface", help="the network interface the nodes use (e.g. eth0)")
    where.add_argument("--address", help="its IPv4 address instead of its name")
    parser.add_argument("--peer", action="append", default=[],
                        help="another host's address, for unicast discovery (repeatable)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="the profile to write")
    args = parser.parse_args(argv)
    try:
        address = args.address or interface_address(args.interface)
        text = render(address, args.peer)
    except ValueError as exc:
        print(f"dds_profile: {exc}", file=sys.stderr)
        return 2
    args.output.write_text(text)
    print(f"dds_profile: {args.output} binds the stack's sockets to {address}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
