"""Flatness-based pressure loop ([NH] eq. 7, 9) against an independent model of [NH] eq. 2b."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneumatic_joint_control.pressure_controller import ChamberPressureController
from pneumatic_joint_description.profile import JointProfile, default_profile, load_profile

DT = 1e-3


@pytest.fixture(params=("default_joint", "hand_axis"))
def profile(request) -> JointProfile:
    return load_profile(request.param)


def chamber_volume(profile: JointProfile, chamber: int, angle: float) -> float:
    sign = 1.0 if chamber == 1 else -1.0
    return profile.v_spec * (profile.phi_max + sign * angle) + profile.v_dead


def simulate_chamber(profile, chamber, controller, p0, demand, angle_of_t, steps, substeps=50):
    """[NH] eq. 2b/2c (dead volume included) integrated with fine Euler sub-steps; the controller
    samples angle, velocity and pressure every DT and its flow is held in between."""
    sign = 1.0 if chamber == 1 else -1.0
    h = DT / substeps
    p = p0
    out = np.empty(steps + 1)
    out[0] = p
    flows = np.empty(steps)
    for k in range(steps):
        t = k * DT
        angle, velocity = angle_of_t(t)
        flow = controller.mass_flow(angle, velocity, p, demand, 0.0, DT)
        flows[k] = flow
        for i in range(substeps):
            a, w = angle_of_t(t + i * h)
            v = chamber_volume(profile, chamber, a)
            p += h * profile.n * (profile.r_gas * profile.temperature * flow
                                  - p * sign * profile.v_spec * w) / v
        out[k + 1] = p
    return out, flows


@pytest.mark.parametrize("chamber", [1, 2])
@pytest.mark.parametrize("angle", [-1.5, 0.0, 1.5])
@pytest.mark.parametrize("gain", [100.0, 150.0, 300.0])
def test_step_response_has_the_designed_time_constant(profile, chamber, angle, gain):
    ctl = ChamberPressureController(profile, chamber, gain, DT)
    p0, demand = 4.0e5, 4.02e5  # small step: the valve must not saturate
    steps = round(5.0 / gain / DT)
    # At a fixed angle the volume is constant and one Euler sub-step is exact.
    p, flows = simulate_chamber(profile, chamber, ctl, p0, demand, lambda t: (angle, 0.0), steps,
                                substeps=1)
    assert np.all(np.abs(flows) < profile.valve.max_mass_flow)
    # Time to 63.2 % of the step, interpolated between samples.
    frac = (p - p0) / (demand - p0)
    k = int(np.argmax(frac >= 1.0 - math.exp(-1.0)))
    t63 = DT * (k - 1 + (1.0 - math.exp(-1.0) - frac[k - 1]) / (frac[k] - frac[k - 1]))
    assert t63 == pytest.approx(1.0 / gain, rel=0.05)
    # The whole sampled response is the designed exponential, without overshoot.
    t = np.arange(steps + 1) * DT
    np.testing.assert_allclose(frac, 1.0 - np.exp(-gain * t), atol=0.01)
    assert frac.max() <= 1.0 + 1e-9


@pytest.mark.parametrize("chamber", [1, 2])
def test_volume_change_is_compensated(profile, chamber):
    """A moving swivel with a constant demand: [NH] eq. 7's n p Vdot/V term keeps p at p_d."""
    amp, om = 1.0, 2.0 * math.pi  # 1 rad, 1 Hz: |phidot| up to 6.3 rad/s

    def motion(t):
        return amp * math.sin(om * t), amp * om * math.cos(om * t)

    ctl = ChamberPressureController(profile, chamber, 150.0, DT)
    p, _ = simulate_chamber(profile, chamber, ctl, 4e5, 4e5, motion, 1000, substeps=20)
    # Without the controller the same motion swings the closed chamber by ~±1.5 bar.
    assert np.max(np.abs(p - 4e5)) < 0.01 * 1.5e5


def test_flow_is_eq7_and_saturates():
    prof = default_profile()
    ctl = ChamberPressureController(prof, 2, 150.0, DT)
    angle, velocity, p, pd, pd_rate = 0.3, -0.8, 3.9e5, 4.0e5, 2e5
    k_eff = (1.0 - math.exp(-150.0 * DT)) / DT
    v2 = prof.v_spec * (prof.phi_max - angle) + prof.v_dead
    v2_dot = -prof.v_spec * velocity
    nu = pd_rate - k_eff * (p - pd)
    expected = v2 / prof.nrt * (nu + prof.n * p * v2_dot / v2)
    assert ctl.mass_flow(angle, velocity, p, pd, pd_rate, DT) == pytest.approx(expected, rel=1e-12)
    limit = prof.valve.max_mass_flow
    assert ctl.mass_flow(0.0, 0.0, 1e5, 7e5, 0.0, DT) == limit
    assert ctl.mass_flow(0.0, 0.0, 7e5, 1e5, 0.0, DT) == -limit


def test_gain_is_rediscretised_for_a_new_dt():
    prof = default_profile()
    ctl = ChamberPressureController(prof, 1, 150.0, DT)
    v1 = prof.v_spec * prof.phi_max + prof.v_dead  # chamber 1 at angle 0
    for dt in (DT, 2e-3, 0.5e-3):
        flow = ctl.mass_flow(0.0, 0.0, 4.0e5, 4.01e5, 0.0, dt)
        # One held step closes the error by exactly 1 - exp(-k dt).
        dp = prof.nrt * flow * dt / v1
        assert dp / 1e3 == pytest.approx(1.0 - math.exp(-150.0 * dt), rel=1e-12)


def test_rejects_bad_arguments():
    prof = default_profile()
    with pytest.raises(ValueError, match="chamber"):
        ChamberPressureController(prof, 3, 150.0, DT)
    with pytest.raises(ValueError, match="gain"):
        ChamberPressureController(prof, 1, 0.0, DT)
