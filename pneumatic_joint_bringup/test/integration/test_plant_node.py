"""The plant executable in its own process, driven over DDS by the test process."""

from __future__ import annotations

import math

import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger

from pneumatic_joint_msgs.msg import LoopTiming, PlantState, ValveCommand
from ros_harness import NodeProcess

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
pytestmark = pytest.mark.integration


def command_sequence(k: int) -> tuple[float, float]:
    """A deterministic, varied valve command for step k (kg/s)."""
    return (2e-4 * math.sin(0.013 * k), -1.5e-4 * math.cos(0.021 * k))


def drive_lockstep(probe, steps: int, namespace: str = "") -> list[tuple]:
    """Act as the controller: answer each PlantState with command_sequence(step)."""
    states: list[tuple] = []
    prefix = f"{namespace}/" if namespace else ""
    pub = probe.member_publisher(ValveCommand, f"{prefix}valve_command", QOS)

    def on_state(msg: PlantState) -> None:
        if states and msg.step < states[-1][0]:
            return  # an old state
        if not states or msg.step > states[-1][0]:
            # One joint: every array has one value.
            assert len(msg.angle) == len(msg.velocity) == len(msg.pressure_1) \
                == len(msg.pressure_2) == 1, msg
            states.append((msg.step, msg.angle[0], msg.velocity[0], msg.pressure_1[0],
                           msg.pressure_2[0]))
        # A repeated state gets the same command again, as the controller answers it: the
        # first answer may go out before the plant's subscription has matched this publisher.
        m1, m2 = command_sequence(len(states) - 1)
        pub.publish(ValveCommand(step=msg.step, mass_flow_1=[m1], mass_flow_2=[m2]))

    sub = probe.node.create_subscription(PlantState, f"{prefix}plant_state", on_state, QOS)
    probe.spin_until(lambda: len(states) >= steps, 60.0, f"{steps} lockstep states")
    probe.node.destroy_subscription(sub)
    probe.node.destroy_publisher(pub)
    return states[:steps]


def test_lockstep_runs_are_identical_and_physical(launch, probe):
    runs = []
    for _ in range(2):
        plant = launch("pneumatic_joint_sim", "plant", params={"mode": "lockstep"})
        runs.append(drive_lockstep(probe, 400))
        assert plant.stop() == 0, plant.output()
    first, second = runs
    assert [s[0] for s in first] == list(range(400)), "steps must be consecutive from 0"
    assert first == second, "two lockstep runs with the same commands must be bit-identical"
    # Over the first 70 steps the commands fill chamber 1 and empty chamber 2.
    p1_start, p2_start = first[0][3], first[0][4]
    assert first[70][3] > p1_start + 1e4
    assert first[70][4] < p2_start - 1e4
    assert first[-1][1] > 0.0, "p1 > p2 must turn the joint positive"


def test_lockstep_plant_under_use_sim_time_still_repeats_and_steps(launch, probe):
    """use_sim_time (the usual launch pattern) makes the node clock the plant's own /clock,
    which stands still while it waits: its repeat of an unanswered state runs on wall time,
    so a controller that joins after the first state still gets one and the plant steps."""
    plant = launch("pneumatic_joint_sim", "plant",
                   params={"mode": "lockstep", "use_sim_time": True})
    states = drive_lockstep(probe, 100)
    assert [s[0] for s in states] == list(range(100))
    assert plant.stop() == 0, plant.output()


def test_joint_states_name_the_joint_as_configured(launch, probe):
    from sensor_msgs.msg import JointState

    launch("pneumatic_joint_sim", "plant", params={"mode": "lockstep", "joint_name": "elbow"})
    seen: list[JointState] = []
    probe.node.create_subscription(JointState, "joint_states", seen.append, QOS)
    plant_states: list[PlantState] = []
    probe.node.create_subscription(PlantState, "plant_state", plant_states.append, QOS)
    drive_lockstep(probe, 50)
    probe.spin_until(lambda: bool(seen), 10, "a joint state")
    assert seen[-1].name == ["elbow"] and len(seen[-1].position) == 1
    assert seen[-1].header.frame_id == "elbow"
    # The plant state names it too: a robot of one joint, named by the joint.
    assert plant_states and plant_states[-1].name == ["elbow"]
    assert plant_states[-1].header.frame_id == "elbow"


def test_a_second_lockstep_plant_on_one_clock_is_warned_about_naming_the_remap(launch, probe):
    """Two lockstep stacks on a domain without a /clock each would mix their times."""
    first = launch("pneumatic_joint_sim", "plant", params={"mode": "lockstep"})
    second = launch("pneumatic_joint_sim", "plant", params={"mode": "lockstep"},
                    namespace="/wrist")
    probe.spin_until(lambda: all("another node publishes /clock" in p.output()
                                 for p in (first, second)), 30, "both plants' warnings")
    assert "-r /clock:=" in first.output()
    # A stack with its own clock is not warned about.
    third = launch("pneumatic_joint_sim", "plant", params={"mode": "lockstep"},
                   namespace="/hand", remaps={"/clock": "/hand/clock"})
    probe.spin_until(lambda: "mode at" in third.output(), 30, "the third plant configured")
    drive_lockstep(probe, 5)
    assert "another node publishes" not in third.output()


@pytest.mark.parametrize("package, executable", [("pneumatic_joint_sim", "plant"),
                                                  ("pneumatic_joint_control", "controller")])
def test_a_realtime_node_under_use_sim_time_is_refused(ros_domain, tmp_path, package,
                                                       executable):
    """Its stamps would all be zero: nothing publishes /clock in realtime."""
    node = NodeProcess(package, executable, tmp_path,
                       {"mode": "realtime", "use_sim_time": True})
    assert node.proc.wait(timeout=60) == 2
    assert "use_sim_time is for lockstep mode" in node.output()


def test_reset_service_returns_the_joint_to_its_initial_state(launch, probe):
    launch("pneumatic_joint_sim", "plant", params={"mode": "lockstep"})
    states = drive_lockstep(probe, 300)
    assert abs(states[-1][1]) > 1e-3
    client = probe.node.create_client(Trigger, "plant/reset")
    response = probe.call(client, Trigger.Request())
    assert response.success
    after = []
    sub = probe.node.create_subscription(
        PlantState, "plant_state", lambda m: after.append(m), QOS)
    probe.spin_until(lambda: any(m.step > states[-1][0] for m in after), 10.0, "state after reset")
    fresh = next(m for m in after if m.step > states[-1][0])
    assert list(fresh.angle) == [states[0][1]] and list(fresh.pressure_1) == [states[0][3]]
    probe.node.destroy_subscription(sub)


@pytest.mark.serial
def test_realtime_plant_closes_valves_without_commands(launch, probe):
    launch("pneumatic_joint_sim", "plant", params={"mode": "realtime"})
    seen: list[PlantState] = []
    sub = probe.node.create_subscription(PlantState, "plant_state", seen.append, QOS)
    probe.spin_until(lambda: len(seen) >= 300, 20.0, "300 realtime states")
    probe.node.destroy_subscription(sub)
    # No controller: zero flow, balanced chambers, the joint stays at rest at its initial state.
    assert all(len(m.angle) == 1 and abs(m.angle[0]) < 1e-9 for m in seen)
    assert max(m.pressure_1[0] for m in seen) - min(m.pressure_1[0] for m in seen) < 1.0
    steps = [m.step for m in seen]
    assert steps == sorted(steps)


@pytest.mark.serial
def test_realtime_plant_integrates_each_step_with_the_answer_to_its_state(launch, probe):
    """Realtime, command_delay_steps 1: step n -> n+1 wants the answer to state n. The probe
    answers only the even states (odd ones are left unanswered, as if their answers were
    late), so every odd step must be counted late, with the newest older command held; the
    count comes from the plant process, on its loop_timing report."""
    # A long command timeout: a stall of this (normally scheduled) probe must not close the
    # valves, which would make a state's command_age 0 (no command) instead of its lateness.
    launch("pneumatic_joint_sim", "plant",
           params={"mode": "realtime", "command_delay_steps": 1, "timing_report_period": 0.2,
                   "command_timeout": 5.0})
    pub = probe.member_publisher(ValveCommand, "valve_command", QOS)
    reports: list[LoopTiming] = []
    probe.node.create_subscription(LoopTiming, "loop_timing", reports.append, QOS)
    skipped: list[int] = []
    answered: list[int] = []
    ages: dict[int, int] = {}

    def on_state(msg: PlantState) -> None:
        if not answered and pub.get_subscription_count() == 0:
            return  # not connected to the plant yet: an answer now would be lost (age 0 after)
        # From the first state integrated with a held command on: until then the plant may
        # not have matched the probe's publisher (discovery is not symmetric), and with no
        # command at all a state's command_age is 0.
        if answered and (ages or msg.command_age > 0):
            ages[msg.step] = msg.command_age
        if msg.step % 2:
            if answered:
                skipped.append(msg.step)
            return
        answered.append(msg.step)
        pub.publish(ValveCommand(step=msg.step, mass_flow_1=[1e-6], mass_flow_2=[-1e-6]))

    sub = probe.node.create_subscription(PlantState, "plant_state", on_state, QOS)
    probe.spin_until(lambda: len(skipped) >= 500, 30.0, "500 unanswered realtime states")
    probe.node.destroy_subscription(sub)
    stopped = len(reports)
    # A report taken after the skipped states were integrated (the loop is at 1 kHz).
    probe.spin_until(lambda: len(reports) >= stopped + 2, 10.0, "two more timing reports")
    plant = [r for r in reports[stopped + 1:] if r.loop == "plant"][-1]
    assert plant.late_commands >= len(skipped), (plant.late_commands, len(skipped))
    assert plant.cycles > 0
    # Each state says how late its command was: every even state follows an unanswered odd
    # one (at least 1 step late); an odd state follows an answered even one (0 when that
    # answer kept its deadline, else 2 or more: never 1). An off-by-one in the
    # step the plant wants would shift this pattern.
    even = [age for step, age in ages.items() if step % 2 == 0 and step > answered[0] + 2]
    odd = [age for step, age in ages.items() if step % 2 and step > answered[0] + 2]
    assert even and all(age >= 1 for age in even)
    assert odd and 1 not in odd and 0 in odd, sorted(set(odd))
