"""The Fast DDS profile for a stack across hosts: the loopback profile on one interface."""

from __future__ import annotations

import re

import pytest

from pneumatic_joint_bringup.dds_profile import interface_address, main, render


def test_the_profile_for_an_interface_binds_to_its_address_alone(tmp_path):
    text = render("198.18.0.1", ["198.18.0.2"])
    addresses = re.findall(r"<address>([\d.]+)</address>", text)
    # The interface's address in the allow-list; initial peers: itself and the other host.
    assert addresses == ["198.18.0.1", "198.18.0.1", "198.18.0.2"]
    assert "127.0.0.1" not in text and "<useBuiltinTransports>false" in text
    with pytest.raises(ValueError, match="loopback"):
        render("127.0.0.1")
    with pytest.raises(ValueError):
        render("198.18.0.300")


def test_an_interface_is_found_by_name_and_a_missing_one_is_refused(tmp_path, capsys):
    assert interface_address("lo") == "127.0.0.1"
    with pytest.raises(ValueError, match="no IPv4 address"):
        interface_address("nosuch0")
    assert main(["--interface", "lo", "-o", str(tmp_path / "p.xml")]) == 2
    assert "loopback" in capsys.readouterr().err
    assert main(["--address", "198.18.0.1", "-o", str(tmp_path / "p.xml")]) == 0
    assert "<address>198.18.0.1</address>" in (tmp_path / "p.xml").read_text()
