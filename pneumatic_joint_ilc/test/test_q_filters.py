"""Zero-phase Q filters: no shift, |Q| <= 1, DC gain 1, constants and ends, O(N) cost."""

import math
import tracemalloc

import numpy as np
import pytest

from pneumatic_joint_ilc.q_filters import ButterworthQ, GaussianQ, IdentityQ

DT = 1e-3
FILTERS = [
    GaussianQ(sigma_samples=10),
    GaussianQ(cutoff_hz=5.0, dt=DT),
    GaussianQ(sigma_samples=0.6),
    ButterworthQ(2, 10.0, DT),
    ButterworthQ(4, 3.0, DT),
    IdentityQ(),
]
IDS = [repr(f) for f in FILTERS]
OMEGA = np.linspace(0.0, math.pi, 2049)


@pytest.mark.parametrize("q", FILTERS, ids=IDS)
def test_symmetric_pulse_keeps_its_peak_and_symmetry(q):
    k = np.arange(2001)
    pulse = np.exp(-0.5 * ((k - 1000) / 30.0) ** 2)
    out = q.apply(pulse)
    assert int(np.argmax(out)) == 1000
    # symmetric up to the forward-backward start-up at the far ends (sosfiltfilt)
    np.testing.assert_allclose(out, out[::-1], atol=1e-3 * out.max())


@pytest.mark.parametrize("q", FILTERS, ids=IDS)
def test_response_is_real_bounded_with_unit_dc_gain(q):
    h = q.frequency_response(OMEGA)
    assert h.shape == OMEGA.shape
    assert np.isrealobj(h)
    assert h[0] == pytest.approx(1.0, abs=1e-12)
    assert np.all(h <= 1.0 + 1e-12)
    assert np.all(h >= -1e-6)


@pytest.mark.parametrize("q", FILTERS, ids=IDS)
@pytest.mark.parametrize("n", [1, 2, 7, 500, 7000])
def test_constant_table_passes_unchanged(q, n):
    table = np.full(n, -0.37)
    np.testing.assert_allclose(q.apply(table), table, rtol=0, atol=1e-12)


@pytest.mark.parametrize("q", FILTERS[:5], ids=IDS[:5])
def test_applied_filter_matches_its_frequency_response(q):
    n = 20000
    k = np.arange(n)
    for omega in (0.002, 0.02, 0.06):
        x = np.cos(omega * k)
        y = q.apply(x)
        middle = slice(n // 4, 3 * n // 4)  # away from the ends
        gain = np.max(np.abs(y[middle])) / np.max(np.abs(x[middle]))
        assert gain == pytest.approx(float(q.frequency_response(np.array(omega))), abs=2e-3)
        # zero phase: the output peaks where the input does
        assert abs(int(np.argmax(y[middle])) - int(np.argmax(x[middle]))) <= 1


@pytest.mark.parametrize("q", [GaussianQ(cutoff_hz=8.0, dt=DT), ButterworthQ(2, 8.0, DT),
                               ButterworthQ(5, 8.0, DT)], ids=repr)
def test_cutoff_is_the_minus_3_db_frequency(q):
    omega_c = 2 * math.pi * 8.0 * DT
    assert float(q.frequency_response(np.array(omega_c))) == pytest.approx(
        1 / math.sqrt(2), rel=2e-3)


def test_gaussian_sigma_and_cutoff_are_related_as_documented():
    q = GaussianQ(cutoff_hz=8.834, dt=DT)
    assert q.sigma_samples == pytest.approx(math.sqrt(math.log(2)) / (2 * math.pi * 8.834 * DT))
    assert GaussianQ(sigma_samples=15, dt=DT).cutoff_hz == pytest.approx(8.834, rel=1e-3)


@pytest.mark.parametrize("q", [GaussianQ(sigma_samples=10), ButterworthQ(2, 10.0, DT)],
                         ids=repr)
def test_end_samples_are_filtered_like_the_interior(q):
    # Even reflection: noise in the first and last entries is smoothed too (odd reflection
    # would pass the end samples through unfiltered).
    rng = np.random.default_rng(0)
    noise = rng.standard_normal((200, 400))
    out = np.array([q.apply(row) for row in noise])
    end_std = out[:, [0, -1]].std()
    interior_std = out[:, 150:250].std()
    assert end_std < 0.5
    assert end_std < 3 * interior_std


@pytest.mark.parametrize("q", [GaussianQ(sigma_samples=40), ButterworthQ(2, 2.0, DT)],
                         ids=repr)
def test_large_table_is_filtered_quickly(q):
    table = np.random.default_rng(1).standard_normal(100_000)
    tracemalloc.start()
    out = q.apply(table)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50 * table.nbytes  # O(N) memory: a dense N x N Q would need 80 GB
    assert out.shape == table.shape and np.all(np.isfinite(out))


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="exactly one"):
        GaussianQ()
    with pytest.raises(ValueError, match="exactly one"):
        GaussianQ(sigma_samples=3, cutoff_hz=5)
    with pytest.raises(ValueError, match="cutoff_hz"):
        GaussianQ(cutoff_hz=600.0, dt=DT)
    with pytest.raises(ValueError, match="sigma_samples"):
        GaussianQ(sigma_samples=0)
    with pytest.raises(ValueError, match="order"):
        ButterworthQ(0, 5.0, DT)
    with pytest.raises(ValueError, match="cutoff_hz"):
        ButterworthQ(2, 0.0, DT)
    with pytest.raises(ValueError, match="1-D"):
        GaussianQ(sigma_samples=3).apply(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="NaN"):
        ButterworthQ(2, 5.0, DT).apply(np.array([0.0, math.nan, 1.0]))
