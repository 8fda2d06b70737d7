"""Fixtures of the launch-free integration tests (see ``ros_harness.py`` beside them)."""

from __future__ import annotations

import os

import pytest
import rclpy

from pneumatic_joint_bringup.domain import own_domain
from pneumatic_joint_runtime.membership import new_key_file
from ros_harness import INSTALL, NodeProcess, TestNode, new_context

HERE = os.path.dirname(__file__)


def pytest_collection_modifyitems(items):
    """Every test of this folder is an integration test (pytestmark in a conftest would not
    mark them): make test runs them apart from the ROS-free tests."""
    for item in items:
        if str(item.fspath).startswith(HERE):
            item.add_marker(pytest.mark.integration)


@pytest.fixture(scope="session")
def ros_domain():
    """A ROS_DOMAIN_ID no other process on this machine uses, for the whole session."""
    if not (INSTALL / "pneumatic_joint_sim" / "lib").exists():
        pytest.fail("the workspace is not built: run the README's test command (make test)")
    if not os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE"):
        pytest.fail("the loopback-only Fast DDS profile is not set: run the README's test "
                    "command (make test), or source tools/ros_env.sh")
    with own_domain() as reserved:
        yield reserved


@pytest.fixture(scope="session")
def ros_context(ros_domain):
    context = new_context(ros_domain)
    yield context
    rclpy.shutdown(context=context)


@pytest.fixture(scope="session")
def member_key(tmp_path_factory):
    """The key file of the nodes ``launch`` starts, and of a ``probe`` that plays a member."""
    return new_key_file(tmp_path_factory.mktemp("stack_key"))


@pytest.fixture
def probe(ros_context, member_key):
    node = TestNode(ros_context, key_file=member_key)
    yield node
    node.destroy()


@pytest.fixture
def launch(ros_domain, tmp_path, member_key):
    """Start node executables; at teardown every one still running is stopped with SIGINT.

    Every node gets ``member_key`` as its ``key_file`` unless the test gives one.
    """
    started: list[NodeProcess] = []

    def start(package: str, name: str, **kwargs) -> NodeProcess:
        kwargs["params"] = {"key_file": str(member_key), **(kwargs.get("params") or {})}
        process = NodeProcess(package, name, tmp_path, **kwargs)
        started.append(process)
        return process

    yield start
    codes = [(process, process.stop()) for process in started]  # stop all before judging
    for process, code in codes:
        assert code == 0, f"{process.name} exited with {code}:\n{process.output()[-3000:]}"
