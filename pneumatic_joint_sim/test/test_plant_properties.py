"""Property tests of the joint model, sensor noise and plant simulator (hypothesis).

Random command sequences, including saturating, NaN and infinite commands, and random loads
up to absurd magnitudes, from random initial states of both shipped profiles.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pneumatic_joint_description.profile import load_profile
from pneumatic_joint_sim.model import ANGLE, FLOW1, FLOW2, P1, P2, PneumaticJointModel
from pneumatic_joint_sim.sensor_noise import NoiseLevels, SensorNoise
from pneumatic_joint_sim.simulator import PlantSimulator

DT = 1e-3


@functools.cache
def model_for(name: str, friction: bool) -> PneumaticJointModel:
    profile = load_profile(name)
    return PneumaticJointModel(profile if friction else profile.without_friction(), DT)


# Flows as fractions of the valve limit (scaled per profile), plus raw floats of any size.
flow_fraction = st.one_of(
    st.floats(-1.5, 1.5),
    st.sampled_from([-1.0, 1.0, 0.0]),
    st.floats(allow_nan=True, allow_infinity=True).map(lambda v: v * 1e6),  # ~anything / max
)
load_torque = st.one_of(
    st.floats(-20.0, 20.0),
    st.sampled_from([1e300, -1e300, math.nan, math.inf, -math.inf]),
    st.floats(allow_nan=True, allow_infinity=True),
)


@st.composite
def scenarios(draw):
    """(model, initial state, [(command, load), ...]); commands are held 1 to 40 steps."""
    model = model_for(draw(st.sampled_from(["default_joint", "hand_axis"])), draw(st.booleans()))
    prof = model.profile
    x0 = model.initial_state(
        angle=draw(st.floats(-prof.phi_max, prof.phi_max)),
        p1=draw(st.floats(0.0, 1.5 * prof.p_supply)),
        p2=draw(st.floats(0.0, 1.5 * prof.p_supply)))
    segment = st.tuples(flow_fraction, flow_fraction, load_torque, st.integers(1, 40))
    inputs = []
    for f1, f2, load, hold in draw(st.lists(segment, min_size=1, max_size=6)):
        m_max = prof.valve.max_mass_flow
        inputs += [((f1 * m_max, f2 * m_max), load)] * hold
    return model, x0, inputs


def simulate(model, x0, inputs):
    out = [x0]
    for cmd, load in inputs:
        out.append(model.step(out[-1], cmd, load))
    return np.array(out)


@settings(max_examples=150, deadline=None)
@given(scenarios())
def test_state_stays_physical(scenario):
    model, x0, inputs = scenario
    prof = model.profile
    traj = simulate(model, x0, inputs)
    assert np.all(np.isfinite(traj))
    assert np.all(np.abs(traj[:, ANGLE]) <= prof.phi_max)
    assert np.all(traj[:, [P1, P2]] >= 0.0)
    assert np.all(np.abs(traj[:, [FLOW1, FLOW2]]) <= prof.valve.max_mass_flow)


@settings(max_examples=50, deadline=None)
@given(scenarios())
def test_stepping_is_deterministic(scenario):
    model, x0, inputs = scenario
    first = simulate(model, x0, inputs)
    fresh = PneumaticJointModel(model.profile, DT)  # a new instance holds no hidden state
    assert first.tobytes() == simulate(fresh, x0.copy(), inputs).tobytes()


noise_levels = st.builds(NoiseLevels, st.floats(0.0, 1e-2), st.floats(0.0, 1.0),
                         st.floats(0.0, 1e4))


@settings(max_examples=50, deadline=None)
@given(noise_levels, st.integers(0, 2 ** 63), st.integers(1, 30))
def test_same_seed_same_noise(levels, seed, count):
    x = np.array([0.3, -0.1, 4e5, 2e5, 0.0, 0.0])
    a, b = SensorNoise(levels, seed), SensorNoise(levels, seed)
    assert [a.measure(x) for _ in range(count)] == [b.measure(x) for _ in range(count)]


@settings(max_examples=10, deadline=None)
@given(noise_levels.filter(lambda lv: min(lv.angle_std, lv.velocity_std, lv.pressure_std)
                           > 1e-12),
       st.integers(0, 2 ** 63))
def test_noise_std_matches_levels(levels, seed):
    noise = SensorNoise(levels, seed)
    x = np.array([1.0, 0.5, 3e5, 5e5, 0.0, 0.0])
    err = np.array([noise.measure(x) for _ in range(20000)]) - x[:4]
    measured = np.std(err, axis=0)
    stds = [levels.angle_std, levels.velocity_std, levels.pressure_std, levels.pressure_std]
    # relative standard error of a std estimate from N samples is 1/sqrt(2N) = 0.5 %, so
    # 3 % is a 6-sigma bound: this test does not flake
    assert measured == pytest.approx(stds, rel=0.03)


@settings(max_examples=30, deadline=None)
@given(scenarios(), noise_levels, st.integers(0, 2 ** 32))
def test_simulator_reset_reproduces_run(scenario, levels, seed):
    model, x0, inputs = scenario
    sim = PlantSimulator(model.profile, DT, noise=levels, seed=seed, initial_angle=x0[ANGLE],
                         initial_p1=x0[P1], initial_p2=x0[P2])

    def run():
        sim.reset()
        out = []
        for cmd, load in inputs:
            out.append((sim.measure(), sim.state.tobytes()))
            sim.advance(cmd, load)
        return out, sim.step_index

    assert run() == run()
    assert sim.step_index == len(inputs)
