"""Physics checks of the joint model, its sensor noise and the plant simulator.

Every expected value is computed independently of the model (closed-form physics or a separate
step-level solution of the valve lag), for both shipped joint profiles.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneumatic_joint_description.profile import load_profile
from pneumatic_joint_sim.model import (
    ANGLE,
    FLOW1,
    FLOW2,
    P1,
    P2,
    PRESSURE_LIMIT_BAND,
    STATE_SIZE,
    VELOCITY,
    PneumaticJointModel,
    _velocity_kick,
)
from pneumatic_joint_sim.sensor_noise import NoiseLevels, SensorNoise
from pneumatic_joint_sim.simulator import PlantSimulator

DT = 1e-3
PROFILE_NAMES = ("default_joint", "hand_axis")


@pytest.fixture(params=PROFILE_NAMES)
def profile(request):
    return load_profile(request.param)


def chamber_volumes(profile, angle):
    """(V_1, V_2) at ``angle`` (rad), m³: V_spec (phi_max ± angle) + V_dead."""
    return (profile.v_spec * (profile.phi_max + angle) + profile.v_dead,
            profile.v_spec * (profile.phi_max - angle) + profile.v_dead)


def pneumatic_torque(profile, x):
    """Drive torque of the chambers of state ``x``, V_spec (p1 - p2), N m ([NH] eq. 1)."""
    return profile.v_spec * (x[P1] - x[P2])


def run(model, x, cmd, load=0.0, steps=1):
    """Trajectory x(1..steps) under a constant command and load, shape (steps, STATE_SIZE)."""
    out = np.empty((steps, STATE_SIZE))
    for k in range(steps):
        x = model.step(x, cmd, load)
        out[k] = x
    return out


# --- 1. equilibrium ------------------------------------------------------------------------

@pytest.mark.parametrize("friction", [True, False])
def test_balanced_rest_keeps_pressures_constant(profile, friction):
    if not friction:
        profile = profile.without_friction()
    model = PneumaticJointModel(profile, DT)
    x0 = model.initial_state()
    traj = run(model, x0, (0.0, 0.0), steps=2000)
    for i in (P1, P2):
        assert np.max(np.abs(traj[:, i] / x0[i] - 1.0)) <= 1e-9
    assert np.all(traj[:, ANGLE] == x0[ANGLE])
    assert np.all(traj[:, VELOCITY] == 0.0)


# --- 2. polytropic spring ------------------------------------------------------------------

def upward_zero_crossings(t, y):
    """Times where y crosses zero from below, linearly interpolated, s."""
    idx = np.nonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))[0]
    return t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])


@pytest.mark.parametrize("angle0", [0.0, 1.0, -1.5])
def test_closed_chambers_oscillate_at_polytropic_spring_frequency(profile, angle0):
    profile = profile.without_friction()
    model = PneumaticJointModel(profile, DT)
    x0 = model.initial_state(angle=angle0)  # equal pressures: equilibrium at angle0
    x0[VELOCITY] = 0.01  # small kick: linear oscillation about angle0 (amplitude < 1e-3 rad)
    v1, v2 = chamber_volumes(profile, angle0)
    p = profile.p_mean
    stiffness = profile.n * profile.v_spec ** 2 * (p / v1 + p / v2)
    period_expected = 2.0 * math.pi / math.sqrt(stiffness / profile.inertia)

    steps = int(6.5 * period_expected / DT)
    traj = run(model, x0, (0.0, 0.0), steps=steps)
    t = DT * np.arange(1, steps + 1)
    crossings = upward_zero_crossings(t, traj[:, ANGLE] - angle0)
    assert len(crossings) >= 5
    period = (crossings[-1] - crossings[0]) / (len(crossings) - 1)
    assert period == pytest.approx(period_expected, rel=0.02)
    # Closed chambers store the energy: the swing neither grows nor decays.
    amplitude = np.max(np.abs(traj[:, ANGLE] - angle0))
    late = np.max(np.abs(traj[-int(period_expected / DT):, ANGLE] - angle0))
    assert late == pytest.approx(amplitude, rel=0.02)


# --- 3. mass balance -----------------------------------------------------------------------

def lag_reference(commands, max_flow, tau, dt):
    """Independent step-level solution of the valve lag for a held command sequence.

    Returns (mass delivered in each step kg, flow at each step end kg/s), the command saturated
    to ±max_flow and non-finite commands taken as zero.
    """
    decay = math.exp(-dt / tau)
    flow = 0.0
    masses, flows = [], []
    for c in commands:
        c = min(max_flow, max(-max_flow, c)) if math.isfinite(c) else 0.0
        masses.append(c * dt + (flow - c) * tau * (1.0 - decay))
        flow = c + (flow - c) * decay
        flows.append(flow)
    return np.array(masses), np.array(flows)


def test_mass_balance_at_fixed_volume(profile):
    """Joint pressed into the + stop by the load: each chamber's p V / (n R T) follows the
    integral of the lagged valve flow."""
    model = PneumaticJointModel(profile, DT)
    m_max = profile.valve.max_mass_flow
    rng = np.random.default_rng(7)
    steps = 300
    k = np.arange(steps)
    # chamber 1 (large volume at this stop): net filling; chamber 2 (dead volume): back and
    # forth; some commands beyond the valve limit and one non-finite.
    cmd1 = m_max * (0.3 + 0.4 * rng.uniform(-1.0, 1.0, steps))
    cmd1[50:55] = 3.0 * m_max
    cmd2 = m_max * (0.3 * np.sin(2 * np.pi * k / 100) + 0.2 * rng.uniform(-1.0, 1.0, steps))
    cmd2[120:123] = -5.0 * m_max
    cmd2[200] = np.nan
    load = 3.0 * profile.max_torque  # beats any pneumatic torque: the joint stays at the stop

    x = model.initial_state(angle=profile.phi_max)
    volumes = chamber_volumes(profile, profile.phi_max)
    mass = np.empty((steps + 1, 2))
    mass[0] = x[[P1, P2]] * volumes / profile.nrt
    for i in range(steps):
        x = model.step(x, (cmd1[i], cmd2[i]), load)
        assert x[ANGLE] == profile.phi_max
        # precondition: no pressure limit reached, so the chamber gets all of the valve flow
        assert profile.p_atm + PRESSURE_LIMIT_BAND < min(x[P1], x[P2])
        assert max(x[P1], x[P2]) < profile.p_supply - PRESSURE_LIMIT_BAND
        mass[i + 1] = x[[P1, P2]] * volumes / profile.nrt

    for chamber, cmd, flow_index in ((0, cmd1, FLOW1), (1, cmd2, FLOW2)):
        dm_ref, flow_ref = lag_reference(cmd, m_max, profile.valve.time_constant, DT)
        delivered = np.cumsum(dm_ref)
        gross = np.sum(np.abs(dm_ref))
        error = np.max(np.abs(mass[1:, chamber] - mass[0, chamber] - delivered))
        assert error <= 1e-6 * gross  # the scheme is exact at fixed volume (brief: 0.5 %)
        assert x[flow_index] == pytest.approx(flow_ref[-1], rel=1e-9, abs=1e-12 * m_max)


# --- 4. friction ---------------------------------------------------------------------------

@pytest.mark.parametrize("direction", [1.0, -1.0])
@pytest.mark.parametrize("source", ["load", "pressure"])
def test_friction_holds_below_static_torque(profile, direction, source):
    model = PneumaticJointModel(profile, DT)
    torque = direction * 0.8 * profile.friction.static
    if source == "load":
        x0 = model.initial_state()
        load = torque
    else:
        dp = torque / profile.v_spec
        x0 = model.initial_state(p1=profile.p_mean + dp / 2, p2=profile.p_mean - dp / 2)
        load = 0.0
    assert pneumatic_torque(profile, x0) + load == pytest.approx(torque)
    traj = run(model, x0, (0.0, 0.0), load, steps=1000)
    assert np.max(np.abs(traj[:, ANGLE] - x0[ANGLE])) < 1e-4


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_friction_slides_above_static_torque(profile, direction):
    fr = profile.friction
    model = PneumaticJointModel(profile, DT)
    x0 = model.initial_state()
    net = 1.2 * fr.static
    traj = run(model, x0, (0.0, 0.0), direction * net, steps=1000)
    # Early on the pneumatic spring is negligible, friction lies between τ_c and τ_s.
    t = 0.01
    w = direction * traj[int(t / DT) - 1, VELOCITY]
    assert 0.9 * (net - fr.static) / profile.inertia * t <= w
    assert w <= (net - fr.coulomb) / profile.inertia * t
    assert direction * (traj[-1, ANGLE] - x0[ANGLE]) > 1e-2


def test_without_friction_free_acceleration(profile):
    """No friction at all: a torque of 1 % of τ_s accelerates the joint as J predicts."""
    model = PneumaticJointModel(profile.without_friction(), DT)
    torque = 0.01 * profile.friction.static
    t = 0.02
    traj = run(model, model.initial_state(), (0.0, 0.0), torque, steps=round(t / DT))
    assert traj[-1, ANGLE] == pytest.approx(0.5 * torque / profile.inertia * t * t, rel=0.02)


def test_the_velocity_kick_applies_the_friction_curve(profile):
    """Sliding at w, a kick of duration d decelerates the joint by the Stribeck torque at w
    plus the viscous torque at the kicked velocity (implicit); at rest, static friction
    balances a drive up to τ_s and no more; without friction only the drive acts."""
    fr, inertia, d = profile.friction, profile.inertia, 1e-6
    kick = _velocity_kick(profile, d)
    for w in (1e-3, fr.stribeck_velocity, 0.5, 5.0):
        stribeck = fr.coulomb + (fr.static - fr.coulomb) * math.exp(-((w / fr.stribeck_velocity)
                                                                      ** 2))
        assert inertia * w / d > fr.static  # it slides
        kicked = kick(w, 0.0)
        friction = inertia * (w - kicked) / d
        assert friction == pytest.approx(stribeck + fr.viscous * kicked, rel=1e-9)
        assert kick(-w, 0.0) == -kicked
    assert kick(0.0, 0.5 * fr.static) == 0.0  # balanced: it sticks
    kicked = kick(0.0, -3.0 * fr.static)  # over τ_s: it slides, against τ_s at most
    assert inertia * kicked / d == pytest.approx(-3.0 * fr.static + fr.static
                                                 - fr.viscous * kicked, rel=1e-9)
    free = _velocity_kick(profile.without_friction(), d)
    assert free(0.3, 1.0) == 0.3 + d / inertia * 1.0


# --- 5. end stops --------------------------------------------------------------------------

@pytest.mark.parametrize("direction", [1.0, -1.0])
@pytest.mark.parametrize("load_factor", [1.0, 1e6])
def test_end_stops_hold_the_joint(profile, direction, load_factor):
    model = PneumaticJointModel(profile, DT)
    m_max = profile.valve.max_mass_flow
    cmd = (direction * m_max, -direction * m_max)  # pressurise the driving chamber, vent other
    traj = run(model, model.initial_state(), cmd, direction * load_factor * profile.max_torque,
               steps=1000)
    assert np.all(np.isfinite(traj))
    assert np.all(np.abs(traj[:, ANGLE]) <= profile.phi_max)
    assert np.all(traj[:, [P1, P2]] >= 0.0)
    assert traj[-1, ANGLE] == direction * profile.phi_max
    assert traj[-1, VELOCITY] == 0.0
    # The stop does not glue: reversing the drive swings the joint back out.
    back = run(model, traj[-1], (-cmd[0], -cmd[1]), -direction * profile.max_torque, steps=100)
    assert direction * (back[-1, ANGLE] - traj[-1, ANGLE]) < -0.1


# --- 6. valve limits -----------------------------------------------------------------------

def held_at_stop(model, profile):
    """Initial state at the - stop (chamber 1 = dead volume) and the load that keeps it there."""
    return model.initial_state(angle=-profile.phi_max), -3.0 * profile.max_torque


@pytest.mark.parametrize("where", ["centre", "stop"])
def test_valve_cannot_fill_above_supply_or_vent_below_ambient(profile, where):
    model = PneumaticJointModel(profile, DT)
    m_max = profile.valve.max_mass_flow
    if where == "centre":  # symmetric: no torque, the joint stays at rest
        x0, load = model.initial_state(), 0.0
    else:  # chamber 1 is the stiff dead volume
        x0, load = held_at_stop(model, profile)
    fill = run(model, x0, (m_max, m_max), load, steps=2000)
    vent = run(model, x0, (-m_max, -m_max), load, steps=2000)
    assert np.all(fill[:, ANGLE] == x0[ANGLE]) and np.all(vent[:, ANGLE] == x0[ANGLE])
    assert np.max(fill[:, [P1, P2]]) <= profile.p_supply * (1 + 1e-12)
    assert np.min(vent[:, [P1, P2]]) >= profile.p_atm * (1 - 1e-12)
    # ... but they get there: the fade band is the only pressure the valve gives up.
    assert np.min(fill[-1, [P1, P2]]) >= profile.p_supply - PRESSURE_LIMIT_BAND
    assert np.max(vent[-1, [P1, P2]]) <= profile.p_atm + PRESSURE_LIMIT_BAND


# --- inputs and API contract ---------------------------------------------------------------

def test_command_handling(profile):
    model = PneumaticJointModel(profile, DT)
    m_max = profile.valve.max_mass_flow
    x0 = model.initial_state()
    zero = model.step(x0, (0.0, 0.0))
    assert np.array_equal(model.step(x0, (math.nan, math.inf)), zero)
    assert np.array_equal(model.step(x0, (0.0, 0.0), math.nan), zero)
    assert np.array_equal(model.step(x0, (1e300, -1e300)), model.step(x0, (m_max, -m_max)))


def test_step_is_pure(profile):
    model = PneumaticJointModel(profile, DT)
    x0 = model.initial_state(angle=0.3)
    before = x0.copy()
    x1 = model.step(x0, (1e-4, -1e-4), 0.1)
    assert np.array_equal(x0, before)
    assert x1 is not x0 and x1.shape == (STATE_SIZE,) and x1.dtype == np.float64
    assert np.array_equal(model.step(before, (1e-4, -1e-4), 0.1), x1)


def test_substeps_and_initial_state_validation(profile):
    model = PneumaticJointModel(profile, DT)
    assert model.substeps * PneumaticJointModel.max_substep(profile) >= DT
    with pytest.raises(ValueError, match="sub-steps"):
        PneumaticJointModel(profile, DT, substeps=model.substeps - 1)
    assert PneumaticJointModel(profile, DT, substeps=model.substeps + 5).substeps == \
        model.substeps + 5
    x0 = model.initial_state(angle=0.2, p1=3e5)
    assert x0.tolist() == [0.2, 0.0, 3e5, profile.p_mean, 0.0, 0.0]
    with pytest.raises(ValueError):
        model.initial_state(angle=profile.phi_max + 1e-6)
    with pytest.raises(ValueError):
        model.initial_state(p2=-1.0)


# --- sensor noise --------------------------------------------------------------------------

def test_zero_noise_is_exact():
    noise = SensorNoise(NoiseLevels(), seed=3)
    x = np.array([0.123456789, -1.5e-7, 412345.678, 99999.999, 1e-4, -1e-4])
    assert noise.measure(x) == (x[0], x[1], x[2], x[3])


def test_noise_statistics_match_levels():
    levels = NoiseLevels(angle_std=1e-4, velocity_std=2e-3, pressure_std=150.0)
    noise = SensorNoise(levels, seed=11)
    x = np.array([0.5, -0.2, 4e5, 3e5, 0.0, 0.0])
    samples = np.array([noise.measure(x) for _ in range(20000)]) - x[:4]
    stds = (levels.angle_std, levels.velocity_std, levels.pressure_std, levels.pressure_std)
    for channel, std in enumerate(stds):
        assert np.std(samples[:, channel]) == pytest.approx(std, rel=0.03)
        assert abs(np.mean(samples[:, channel])) < 5 * std / math.sqrt(len(samples))
    assert abs(np.corrcoef(samples[:, 2], samples[:, 3])[0, 1]) < 0.05  # independent sensors


def test_noise_reset_restarts_sequence():
    noise = SensorNoise(NoiseLevels(angle_std=1e-3), seed=5)
    x = np.zeros(STATE_SIZE)
    first = [noise.measure(x) for _ in range(10)]
    noise.reset()
    assert [noise.measure(x) for _ in range(10)] == first
    assert [SensorNoise(NoiseLevels(angle_std=1e-3), seed=6).measure(x)] != first[:1]


def test_noise_levels_are_validated():
    with pytest.raises(ValueError):
        NoiseLevels(pressure_std=-1.0)
    with pytest.raises(ValueError):
        NoiseLevels(angle_std=math.nan)


# --- plant simulator -----------------------------------------------------------------------

def test_simulator_matches_model_and_resets(profile):
    levels = NoiseLevels(angle_std=1e-4, velocity_std=1e-3, pressure_std=100.0)
    sim = PlantSimulator(profile, DT, noise=levels, seed=42, initial_angle=0.1)
    model = PneumaticJointModel(profile, DT)
    noise = SensorNoise(levels, seed=42)
    x = model.initial_state(angle=0.1)
    m_max = profile.valve.max_mass_flow
    commands = [(0.5 * m_max * math.sin(0.01 * k), -0.3 * m_max) for k in range(200)]

    assert sim.step_index == 0 and np.array_equal(sim.state, x)
    measured = []
    for k, cmd in enumerate(commands):
        assert sim.step_index == k
        assert sim.measure() == noise.measure(x)  # the offline path gives the same numbers
        assert sim.measure() == sim.measure()  # one measurement per step, however often read
        measured.append(sim.measure())
        sim.advance(cmd, 0.05)
        x = model.step(x, cmd, 0.05)
        assert np.array_equal(sim.state, x)
    final = sim.state
    sim.state[0] = 99.0  # a copy: the true state cannot be changed from outside
    assert np.array_equal(sim.state, final)

    sim.reset()
    assert sim.step_index == 0
    for cmd, expected in zip(commands, measured, strict=True):
        assert sim.measure() == expected
        sim.advance(cmd, 0.05)
    assert np.array_equal(sim.state, final)
