"""Position loop ([NH] eq. 10 + feedforward + damping, anti-windup), torque split ([NH]
eq. 21-22) and the composed joint controller."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneumatic_joint_control.joint_controller import (
    ControllerGains,
    GainsError,
    JointController,
    Measurement,
    Reference,
    load_gains,
)
from pneumatic_joint_control.position_controller import PositionController
from pneumatic_joint_control.torque_split import TorqueSplit
from pneumatic_joint_control.trajectory_generators import DEFAULT_REST_MOVE
from pneumatic_joint_description.profile import default_profile

DT = 1e-3
# --- position loop -----------------------------------------------------------------------
def test_feedback_law():
    pc = PositionController(kp=10.0, ki=40.0, kd=0.8, inertia=0.02, torque_limit=5.0)
    pc.integral = 0.01
    tau = pc.update(error=0.02, velocity_error=-0.1, acceleration_ref=3.0, jerk_ref=50.0, dt=DT,
                    torque_offset=0.2, torque_offset_rate=1.5)
    integral = 0.01 + 0.02 * DT
    fb = 0.02 * 3.0 + 0.8 * -0.1 + 10.0 * 0.02 + 40.0 * integral
    assert pc.integral == pytest.approx(integral)
    assert pc.tau_feedback == pytest.approx(fb - 0.02 * 3.0)  # J phi_dd_d is feedforward
    assert tau == pc.tau_total == pytest.approx(fb + 0.2)
    assert pc.tau_rate == pytest.approx(0.02 * 50.0 + 10.0 * -0.1 + 40.0 * 0.02 + 1.5)
    pc.reset()
    assert pc.integral == 0.0 and pc.tau_total == 0.0


def test_torque_rate_is_the_derivative_of_the_torque():
    """Along a smooth motion taudot matches the finite difference of tau (the kd term excepted,
    whose rate is deliberately left to the pressure feedback)."""
    pc = PositionController(kp=9.4, ki=39.0, kd=0.0, inertia=0.02, torque_limit=100.0)
    traj = DEFAULT_REST_MOVE
    t = np.arange(traj.samples) * DT
    angle = 0.9 * traj.angle + 0.01 * np.sin(3 * t)  # a lagging, imperfect joint
    velocity = 0.9 * traj.velocity + 0.03 * np.cos(3 * t)
    tau, rate = np.empty(traj.samples), np.empty(traj.samples)
    for k in range(traj.samples):
        tau[k] = pc.update(traj.angle[k] - angle[k], traj.velocity[k] - velocity[k],
                           traj.acceleration[k], traj.jerk[k], DT)
        rate[k] = pc.tau_rate
    fd = np.gradient(tau, DT)
    scale = np.abs(rate).max()
    assert np.max(np.abs(fd[1:-1] - rate[1:-1])) < 2e-3 * scale


def test_anti_windup_holds_the_integral_while_saturated():
    pc = PositionController(kp=10.0, ki=40.0, kd=0.0, inertia=0.02, torque_limit=1.0)
    for _ in range(2000):  # 2 s with an error the torque limit cannot remove
        tau = pc.update(0.5, 0.0, 0.0, 0.0, DT)
    assert tau == pc.tau_total == 1.0 and pc.tau_rate == 0.0  # saturated
    assert pc.integral == 0.0  # kp e alone already saturates: nothing may wind up
    # The error reverses: the output leaves the limit at once, not after unwinding.
    pc.update(-0.05, 0.0, 0.0, 0.0, DT)
    assert pc.tau_total == pytest.approx(10.0 * -0.05 + 40.0 * -0.05 * DT)
    assert pc.tau_rate == pytest.approx(40.0 * -0.05)  # unsaturated: the rate is back


def test_anti_windup_with_offset_and_recovery():
    """Saturation caused by the ILC offset also stops the integration; integrating back out of
    the limit is always allowed."""
    pc = PositionController(kp=1.0, ki=10.0, kd=0.0, inertia=0.02, torque_limit=1.0)
    pc.update(0.1, 0.0, 0.0, 0.0, DT, torque_offset=-2.0)
    assert pc.tau_total == -1.0 and pc.tau_rate == 0.0  # saturated
    assert pc.integral == pytest.approx(0.1 * DT)  # e > 0 drives back out of -limit
    before = pc.integral
    pc.update(-0.1, 0.0, 0.0, 0.0, DT, torque_offset=-2.0)
    assert pc.integral == before  # e < 0 would wind further into -limit


def test_windup_comparison():
    """After a long saturation the clamped integrator recovers far sooner than a naive one."""
    def settle_steps(anti_windup: bool) -> int:
        pc = PositionController(kp=10.0, ki=40.0, kd=0.0, inertia=0.02, torque_limit=1.0)
        for _ in range(3000):
            pc.update(0.5, 0.0, 0.0, 0.0, DT)
            if not anti_windup:
                pc.integral += 0.5 * DT if pc.integral == 0.0 or abs(pc.tau_total) == 1.0 else 0.0
        for k in range(10000):
            if pc.update(-0.01, 0.0, 0.0, 0.0, DT) < 0.0:
                return k
        return 10000
    assert settle_steps(True) == 0
    assert settle_steps(False) > 100


def test_rejects_bad_gains():
    with pytest.raises(ValueError, match="kp"):
        PositionController(kp=-1.0, ki=0.0, kd=0.0, inertia=0.02, torque_limit=1.0)
    with pytest.raises(ValueError, match="torque_limit"):
        PositionController(kp=1.0, ki=0.0, kd=0.0, inertia=0.02, torque_limit=0.0)


# --- torque split ------------------------------------------------------------------------
def test_split_is_eq22_with_rates():
    prof = default_profile()
    split = TorqueSplit.from_profile(prof, 2e4)
    split.split(torque=2.0, torque_rate=10.0, p_mean=4e5)
    assert split.p1_d == pytest.approx(4e5 + 2.0 / (2 * prof.v_spec))
    assert split.p2_d == pytest.approx(4e5 - 2.0 / (2 * prof.v_spec))
    assert split.p1_d_rate == pytest.approx(10.0 / (2 * prof.v_spec))
    assert split.p2_d_rate == pytest.approx(-10.0 / (2 * prof.v_spec))
    # The demands reproduce the torque: V_spec (p1_d - p2_d) = tau ([NH] eq. 1).
    assert prof.v_spec * (split.p1_d - split.p2_d) == pytest.approx(2.0)


def test_split_with_a_time_varying_mean_pressure():
    """Remark 3.3: p_m(t) moves both demands, its rate enters both feedforwards."""
    split = TorqueSplit(1e-5, 1.2e5, 6.8e5)
    split.split(torque=1.0, torque_rate=-4.0, p_mean=3.5e5, p_mean_rate=1e4)
    assert split.p1_d == pytest.approx(3.5e5 + 5e4) and split.p2_d == pytest.approx(3.5e5 - 5e4)
    assert split.p1_d_rate == pytest.approx(1e4 - 2e5)
    assert split.p2_d_rate == pytest.approx(1e4 + 2e5)


@pytest.mark.parametrize("torque, p_mean", [(8.0, 4e5), (-8.0, 4e5), (1.0, 6.7e5), (1.0, 1.3e5)])
def test_split_clamps_demands_and_zeroes_their_rates(torque, p_mean):
    split = TorqueSplit(1e-5, 1.2e5, 6.8e5)
    split.split(torque, 3.0, p_mean, 100.0)
    for p, rate in ((split.p1_d, split.p1_d_rate), (split.p2_d, split.p2_d_rate)):
        assert 1.2e5 <= p <= 6.8e5
        if p in (1.2e5, 6.8e5):
            assert rate == 0.0
        else:
            assert rate != 0.0
    assert {split.p1_d, split.p2_d} & {1.2e5, 6.8e5}


def test_torque_capacity():
    split = TorqueSplit(1e-5, 1.2e5, 6.8e5)
    assert split.torque_capacity(4e5) == pytest.approx(5.6)
    assert split.torque_capacity(5e5) == pytest.approx(2 * 1e-5 * 1.8e5)
    split.split(5.6, 0.0, 4e5)
    assert split.p1_d == pytest.approx(6.8e5) and split.p2_d == pytest.approx(1.2e5)


# --- joint controller and gains ------------------------------------------------------------
@pytest.mark.parametrize("data, match", [
    ({"kp": 1.0, "kx": 2.0}, "unknown"),
    ({"kp": float("nan")}, "finite"),
    ({"kp": "10"}, "number"),
    ({"ki": -1.0}, ">= 0"),
    ({"pressure_gain": 0.0}, "pressure_gain"),
    ({"torque_limit": -1.0}, "torque_limit"),
    ({"pressure_margin": -5.0}, "pressure_margin"),
])
def test_bad_gains_are_rejected(data, match):
    with pytest.raises(GainsError, match=match):
        ControllerGains.from_dict(data)


def test_bad_gains_files(tmp_path):
    with pytest.raises(GainsError, match="cannot read"):
        load_gains(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(GainsError, match="mapping"):
        load_gains(bad)
    bad.write_text("kp: 1.0\nprofiles:\n  hand_axis:\n    kq: 3\n")
    with pytest.raises(GainsError, match="unknown"):
        load_gains(bad, "hand_axis")


def test_torque_limit_follows_the_pressure_clamps():
    prof = default_profile()
    assert JointController(prof, ControllerGains()).torque_limit == pytest.approx(5.6)
    assert JointController(prof, ControllerGains(torque_limit=2.0)).torque_limit == 2.0
    assert JointController(prof, ControllerGains(torque_limit=50.0)).torque_limit == \
        pytest.approx(5.6)
    with pytest.raises(GainsError, match="no torque"):
        JointController(prof, ControllerGains(pressure_margin=3.5e5))


def test_step_composes_the_loops():
    prof = default_profile()
    ctl = JointController(prof, ControllerGains(), DT)
    meas = Measurement(0.1, 0.2, 4.1e5, 3.9e5)
    ref = Reference(0.12, 0.25, 2.0, 10.0)
    out = ctl.step(meas, ref, tau_ilc=0.3, tau_ilc_rate=1.0)
    g = ControllerGains()
    fb = prof.inertia * 2.0 + g.kd * 0.05 + g.kp * 0.02 + g.ki * 0.02 * DT
    assert out.tau_feedback == pytest.approx(fb - prof.inertia * 2.0)
    assert out.tau_total == pytest.approx(fb + 0.3)
    assert out.p1_d == pytest.approx(prof.p_mean + out.tau_total / (2 * prof.v_spec))
    assert out.p2_d == pytest.approx(prof.p_mean - out.tau_total / (2 * prof.v_spec))
    # Both chambers need inflow/outflow in the expected directions.
    assert out.mass_flow_1 > 0 > out.mass_flow_2
    integral = ctl.position.integral
    failed = ctl.step(Measurement(math.nan, 0.2, 4.1e5, 3.9e5), ref)
    assert (failed.mass_flow_1, failed.mass_flow_2) == (0.0, 0.0)
    assert ctl.position.integral == integral
    ctl.reset()
    assert ctl.position.integral == 0.0
    with pytest.raises(ValueError, match="dt"):
        ctl.step(meas, ref, dt=0.0)



def test_integral_deadband_holds_the_integral_for_a_tiny_residual_error():
    """A joint stuck 1e-4 rad off its plateau: inside the deadband the integral (and its share
    of the torque rate) stays put for a whole second; just outside it integrates as usual."""
    g = ControllerGains()
    pc = PositionController(g.kp, g.ki, g.kd, 0.02, 5.0, integral_deadband=2e-4)
    for _ in range(1000):
        pc.update(1e-4, 0.0, 0.0, 0.0, 1e-3)
    assert pc.integral == 0.0
    assert pc.tau_feedback == pytest.approx(g.kp * 1e-4)
    assert pc.tau_rate == 0.0
    for _ in range(1000):
        pc.update(3e-4, 0.0, 0.0, 0.0, 1e-3)
    assert pc.integral == pytest.approx(3e-4 * 1.0)
    assert pc.tau_rate == pytest.approx(g.ki * 3e-4)
    with pytest.raises(ValueError, match="integral_deadband"):
        PositionController(g.kp, g.ki, g.kd, 0.02, 5.0, integral_deadband=-1.0)
