"""Wind generation (deploy_env.wind.distribution) and its reading by the compiled field (deploy_env.wind.field).

Statistical tolerances.  The long-series checks pool ``N_SEEDS = 8`` series of ``N_LONG = 2e5``
samples at V = 30 m/s, dt = 0.1 s (3 m per sample), h = 10 m (L_u = L_v = 67.4 m, L_w = 10 m),
i.e. ~2.4e4 L_u of path.  The relative standard error of a variance estimate is
``sqrt(2 sum_k rho_k^2 / N)``, about 1.5 % per seed for u (measured 1.7 % over 40 seeds) and so
0.6 % pooled: the 5 % bound is ~8 standard errors.  The pooled autocorrelation error (max over
lags up to 5 L) is ~0.01 sigma^2 (bound 0.03 sigma^2), and the integral length scale (the ACF
integrated to 5 L, against the same truncated integral of the theory) has a pooled standard error
of ~1.5 % for v, the worst (bound 8 %).  Seeds are fixed, so the tests are deterministic; a wrong
scale length, intensity, filter order or discretisation moves these by tens of percent.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, signal
from scipy.linalg import expm, solve_continuous_lyapunov

from deploy_env.wind import distribution as wind
from deploy_env.wind import dryden
from deploy_env.wind.distribution import (
    ALTITUDE_MAX,
    W20_LIGHT,
    W20_MODERATE,
    W20_SEVERE,
    WindDistribution,
    build_wind,
    discrete_dryden_filter,
    dryden_autocorrelation,
    dryden_psd,
    dryden_scales,
    dryden_series,
    gust_spec,
    gust_velocity,
    integral_length_scale,
    turbulence_samples,
    validate_wind_vector,
    wind_width,
)
from deploy_env.wind.field import NW_BASE, WIND, wind_at

V, DT, H, W20 = 30.0, 0.1, 10.0, 15.0
N_LONG, N_SEEDS = 200_000, 8
STEP = V * DT  # m between samples


def _acov(x: np.ndarray, maxlag: int) -> np.ndarray:
    """Biased-corrected sample autocovariance (known zero mean) at lags 0..maxlag, by FFT."""
    nfft = 1 << int(math.ceil(math.log2(2 * len(x))))
    f = np.fft.rfft(x, nfft)
    r = np.fft.irfft(f * np.conj(f), nfft)[: maxlag + 1]
    return r / (len(x) - np.arange(maxlag + 1))


@pytest.fixture(scope="module")
def long_series():
    """N_SEEDS independent long series, shape (N_SEEDS, N_LONG, 3)."""
    return np.stack(
        [dryden_series(np.random.default_rng(s), N_LONG, DT, V, H, W20) for s in range(N_SEEDS)]
    )


@pytest.fixture(scope="module")
def scales():
    return dryden_scales(H, W20)


# ---- Dryden: parameters and theory -------------------------------------------------------------


def test_scales_match_mil_f_8785c_formulas():
    h_ft = 100.0
    s = dryden_scales(h_ft * 0.3048, 20.0)
    f = 0.177 + 0.000823 * h_ft
    assert s.L_w == pytest.approx(100.0 * 0.3048, rel=1e-12)
    assert s.L_u == pytest.approx(h_ft / f**1.2 * 0.3048, rel=1e-12)
    assert s.L_v == s.L_u
    assert s.sigma_w == pytest.approx(2.0, rel=1e-12)
    assert s.sigma_u == pytest.approx(2.0 / f**0.4, rel=1e-12)
    assert s.sigma_v == s.sigma_u
    # continuity at the top of the low-altitude model: 0.177 + 0.823 = 1
    top = dryden_scales(ALTITUDE_MAX, 10.0)
    assert top.L_u == pytest.approx(top.L_w, rel=1e-12)
    assert top.sigma_u == pytest.approx(top.sigma_w, rel=1e-12)
    assert (W20_LIGHT, W20_MODERATE, W20_SEVERE) == pytest.approx(
        (7.7167, 15.4333, 23.15), abs=1e-3
    )


@pytest.mark.parametrize("component", ["u", "v", "w"])
def test_psd_and_autocorrelation_are_a_cosine_transform_pair(component):
    L, sigma = 40.0, 1.7
    total, _ = integrate.quad(lambda om: dryden_psd(component, om, L, sigma), 0.0, np.inf)
    assert total == pytest.approx(sigma**2, rel=1e-8)
    for xi in (0.3 * L, L, 2.5 * L):
        r, _ = integrate.quad(
            lambda om: dryden_psd(component, om, L, sigma), 0.0, np.inf, weight="cos", wvar=xi
        )
        assert r == pytest.approx(float(dryden_autocorrelation(component, xi, L, sigma)), abs=1e-8)
    ils, _ = integrate.quad(lambda xi: dryden_autocorrelation(component, xi, L, 1.0), 0, np.inf)
    assert ils == pytest.approx(integral_length_scale(component, L), rel=1e-8)


# ---- Dryden: exact discretisation --------------------------------------------------------------


@pytest.mark.parametrize("component", ["u", "v", "w"])
@pytest.mark.parametrize(("dt", "airspeed", "L"), [(0.01, 25.0, 50.0), (0.2, 40.0, 3.0)])
def test_discrete_filter_reproduces_theoretical_autocorrelation_exactly(component, dt, airspeed, L):
    f = discrete_dryden_filter(component, dt, airspeed, L, sigma=2.0)
    np.testing.assert_allclose(f.P, f.Ad @ f.P @ f.Ad.T + f.Qd, rtol=1e-10, atol=1e-14)
    Ak = np.eye(f.Ad.shape[0])
    for k in range(60):
        R = f.C @ Ak @ f.P @ f.C
        assert R == pytest.approx(
            float(dryden_autocorrelation(component, k * airspeed * dt, L, 2.0)), abs=1e-10
        )
        Ak = f.Ad @ Ak


def test_first_order_ar1_coefficients():
    dt, airspeed, L = 0.05, 20.0, 30.0
    f = discrete_dryden_filter("u", dt, airspeed, L, sigma=3.0)
    a = math.exp(-airspeed * dt / L)
    assert f.Ad[0, 0] == pytest.approx(a, rel=1e-14)
    assert f.Qd[0, 0] == pytest.approx(9.0 * (1.0 - a * a), rel=1e-12)
    # the same filter through Van Loan's construction
    T = L / airspeed
    M = np.array([[1.0 / T, 2.0 * 9.0 / T], [0.0, -1.0 / T]]) * dt
    E = expm(M)
    assert E[1, 1] == pytest.approx(a, rel=1e-12)
    assert E[1, 1] * E[0, 1] == pytest.approx(f.Qd[0, 0], rel=1e-10)


@pytest.mark.parametrize("component", ["v", "w"])
def test_van_loan_noise_matches_continuous_lyapunov(component):
    dt, airspeed, L = 0.02, 30.0, 12.0
    f = discrete_dryden_filter(component, dt, airspeed, L)
    T = L / airspeed
    A = np.array([[-1.0 / T, 0.0], [1.0 / T, -1.0 / T]])
    GGt = np.array([[1.0 / T, 0.0], [0.0, 0.0]])
    Pc = solve_continuous_lyapunov(A, -GGt)
    np.testing.assert_allclose(f.P, Pc, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(f.Qd, Pc - f.Ad @ Pc @ f.Ad.T, rtol=1e-8, atol=1e-14)
    np.testing.assert_allclose(f.Ad, expm(A * dt), rtol=1e-12)


def test_filter_cache_is_reused_and_read_only():
    dryden._unit_filter.cache_clear()
    rng = np.random.default_rng(1)
    for w20 in (3.0, 7.5, 12.0):  # a fresh intensity at each reset still hits the cache
        dryden_series(rng, 50, 0.01, 25.0, 50.0, w20)
    info = dryden._unit_filter.cache_info()
    assert info.misses == 3 and info.hits == 6
    Ad = dryden._unit_filter("v", 0.01, 25.0, 50.0)[0]
    with pytest.raises(ValueError):
        Ad[0, 0] = 0.0
    f = discrete_dryden_filter("v", 0.01, 25.0, 50.0)
    f.Ad[0, 0] = 123.0  # a copy: the cache is untouched
    assert dryden._unit_filter("v", 0.01, 25.0, 50.0)[0][0, 0] != 123.0


# ---- Dryden: sampled statistics ----------------------------------------------------------------


def test_sampled_variance(long_series, scales):
    for j, c in enumerate("uvw"):
        var = np.mean(long_series[:, :, j] ** 2)
        assert var / scales.sigma(c) ** 2 == pytest.approx(1.0, abs=0.05), c


def test_sampled_autocorrelation_and_integral_length_scale(long_series, scales):
    for j, c in enumerate("uvw"):
        L, sigma = scales.length(c), scales.sigma(c)
        K = int(round(5.0 * L / STEP))
        r = np.mean([_acov(x, K) for x in long_series[:, :, j]], axis=0)
        lags = np.arange(K + 1) * STEP
        theory = dryden_autocorrelation(c, lags, L, sigma)
        assert np.max(np.abs(r - theory)) / sigma**2 < 0.03, c
        ils = np.trapezoid(r, lags) / sigma**2
        ils_theory = np.trapezoid(theory, lags) / sigma**2
        # same quadrature (3 m trapezoid, truncated at 5 L) on both sides: for w (L = 10 m) the
        # quadrature itself is 5 % off integral_length_scale = L / 2, checked exactly elsewhere
        assert ils / ils_theory == pytest.approx(1.0, abs=0.08), c


def test_sampled_spectrum(long_series, scales):
    """Welch PSD against the exact spectrum of the sampled process (the aliased Dryden PSD)."""
    fs = 1.0 / DT
    for j, c in enumerate("uvw"):
        L, sigma = scales.length(c), scales.sigma(c)
        f, p = signal.welch(long_series[:, :, j], fs=fs, nperseg=4096, axis=-1)
        p = p.mean(axis=0)
        k = np.arange(1, int(40 * L / STEP))
        Rk = dryden_autocorrelation(c, k * STEP, L, sigma)
        R0 = sigma**2
        exact = 2.0 * DT * (R0 + 2.0 * np.cos(2 * np.pi * np.outer(f, k) * DT) @ Rk)
        band = (f > 0.01) & (f < 0.4 * fs)
        edges = np.geomspace(0.01, 0.4 * fs, 9)
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            sel = band & (f >= lo) & (f < hi)
            assert p[sel].mean() / exact[sel].mean() == pytest.approx(1.0, abs=0.1), (c, lo)
        # below the Nyquist frequency the sampled spectrum is the Dryden spectrum Phi(2 pi f / V)
        low = (f > 0.01) & (f < 0.05 * fs)
        cont = dryden_psd(c, 2 * np.pi * f[low] / V, L, sigma) * 2 * np.pi / V
        np.testing.assert_allclose(exact[low], cont, rtol=0.03)


def test_stationary_from_the_first_sample(scales):
    rng = np.random.default_rng(2024)
    x = np.stack([dryden_series(rng, 6, DT, V, H, W20) for _ in range(3000)])
    for j, c in enumerate("uvw"):
        for k in (0, 1, 5):
            var = np.mean(x[:, k, j] ** 2)
            assert var / scales.sigma(c) ** 2 == pytest.approx(1.0, abs=0.12), (c, k)
        R1 = np.mean(x[:, 0, j] * x[:, 1, j])
        R1_theory = float(dryden_autocorrelation(c, STEP, scales.length(c), scales.sigma(c)))
        assert R1 == pytest.approx(R1_theory, abs=0.12 * scales.sigma(c) ** 2), c


def test_series_deterministic_linear_in_w20_and_zero_without_wind():
    a = dryden_series(np.random.default_rng(5), 300, 0.01, 25.0, 40.0, 6.0)
    b = dryden_series(np.random.default_rng(5), 300, 0.01, 25.0, 40.0, 6.0)
    c = dryden_series(np.random.default_rng(6), 300, 0.01, 25.0, 40.0, 6.0)
    d = dryden_series(np.random.default_rng(5), 300, 0.01, 25.0, 40.0, 12.0)
    assert a.shape == (300, 3)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    np.testing.assert_allclose(d, 2.0 * a, rtol=1e-12)
    z = dryden_series(np.random.default_rng(5), 300, 0.01, 25.0, 40.0, 0.0)
    np.testing.assert_array_equal(z, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"n": 0}, "n"),
        ({"n": 2.5}, "n"),
        ({"dt": 0.0}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"airspeed": -1.0}, "airspeed"),
        ({"altitude_m": 1.0}, "altitude_m"),
        ({"altitude_m": 400.0}, "altitude_m"),
        ({"w20": -1.0}, "w20"),
        ({"w20": float("inf")}, "w20"),
    ],
)
def test_dryden_series_validation(kwargs, field):
    args = {"n": 10, "dt": 0.01, "airspeed": 25.0, "altitude_m": 50.0, "w20": 5.0} | kwargs
    with pytest.raises(ValueError, match=field):
        dryden_series(np.random.default_rng(0), **args)


# ---- gust and the compiled field ---------------------------------------------------------------


def _eval(W, t, x):
    out = np.empty(3)
    wind_at(W, t, x, out)
    return out


def test_wind_at_reproduces_packed_gust_and_is_zero_outside():
    mean = np.array([3.0, -4.0, 0.5])
    peak, x0, dm = np.array([2.0, -6.0, 1.0]), 7.0, 12.0
    scen = {"wind": mean, "gust": {"peak": peak, "start": x0, "half_length": dm}}
    W = build_wind(scen, np.random.default_rng(0), 1.0, 0.01, 25.0)
    for x in np.linspace(x0 - 5.0, x0 + 2 * dm + 5.0, 97):
        s = x - x0
        shape = 0.5 * (1.0 - math.cos(math.pi * s / dm)) if 0.0 < s < 2.0 * dm else 0.0
        np.testing.assert_allclose(_eval(W, 0.3, x), mean + shape * peak, rtol=0, atol=1e-12)
        np.testing.assert_allclose(gust_velocity(x, peak, x0, dm), shape * peak, atol=1e-12)
    np.testing.assert_allclose(_eval(W, 0.0, x0 + dm), mean + peak, atol=1e-12)  # the peak
    for x in (x0 - 1.0, x0, x0 + 2 * dm, x0 + 2 * dm + 1.0, -100.0, 1e4):
        np.testing.assert_array_equal(_eval(W, 0.5, x), mean)


def test_wind_at_interpolates_turbulence_linearly_and_holds_the_ends():
    rng = np.random.default_rng(11)
    dist = WindDistribution(gust=True, turbulence=True, turbulence_w20=(10.0, 10.0))
    scen = dist.sample(rng)
    duration, dt = 0.5, 0.02
    W = build_wind(scen, rng, duration, dt, 25.0)
    n = turbulence_samples(duration, dt)
    assert n == 27 and W.shape == (wind_width(duration, dt),)
    assert W[WIND.TURB_DT] == dt and W[WIND.TURB_N] == n
    samples = W[WIND.TURB :].reshape(n, 3)
    assert np.any(samples != 0.0)
    x = -50.0  # before the gust: only the mean and the turbulence
    base = scen["wind"]
    for k in range(n):
        np.testing.assert_allclose(_eval(W, k * dt, x), base + samples[k], atol=1e-12)
    for k in range(n - 1):
        for a in (0.25, 0.5, 0.9):
            expected = base + (1 - a) * samples[k] + a * samples[k + 1]
            np.testing.assert_allclose(_eval(W, (k + a) * dt, x), expected, atol=1e-12)
    np.testing.assert_allclose(_eval(W, -1.0, x), base + samples[0], atol=1e-12)
    np.testing.assert_allclose(_eval(W, 10.0, x), base + samples[-1], atol=1e-12)
    # the samples cover [0, duration] with room to spare
    assert (n - 1) * dt >= duration
    # gust and turbulence add
    g = scen["gust"]
    xg = g["start"] + g["half_length"]
    np.testing.assert_allclose(_eval(W, 3 * dt, xg), base + g["peak"] + samples[3], atol=1e-12)


def test_turbulence_off_pads_and_wind_at_ignores_the_padding():
    scen = {"wind": np.array([1.0, 2.0, 3.0]), "gust": None, "turbulence": None}
    W = build_wind(scen, np.random.default_rng(0), 0.8, 0.01, 25.0)
    assert W.shape == (wind_width(0.8, 0.01),)
    assert W[WIND.TURB_DT] == 0.0 and W[WIND.TURB_N] == 0.0
    np.testing.assert_array_equal(W[NW_BASE:], 0.0)
    W[NW_BASE:] = 1e6  # garbage in the padding changes nothing
    for t in (0.0, 0.3, 5.0):
        np.testing.assert_array_equal(_eval(W, t, 10.0), [1.0, 2.0, 3.0])


def test_build_wind_deterministic_given_rng():
    dist = WindDistribution(gust=True, turbulence=True)

    def one(seed):
        rng = np.random.default_rng(seed)
        return build_wind(dist.sample(rng), rng, 1.0, 0.01, 25.0)

    np.testing.assert_array_equal(one(3), one(3))
    assert not np.array_equal(one(3), one(4))


@settings(max_examples=40, deadline=None)
@given(
    duration=st.floats(0.0, 3.0),
    dt=st.floats(0.002, 0.5),
    gust=st.booleans(),
    turbulence=st.booleans(),
    seed=st.integers(0, 2**32 - 1),
)
def test_build_wind_width_is_fixed(duration, dt, gust, turbulence, seed):
    rng = np.random.default_rng(seed)
    scen = WindDistribution(gust=gust, turbulence=turbulence).sample(rng)
    W = build_wind(scen, rng, duration, dt, 25.0)
    n = turbulence_samples(duration, dt)
    assert W.shape == (wind_width(duration, dt),) == (NW_BASE + 3 * n,)
    assert n == math.ceil(duration / dt - 1e-6) + 2 or n == math.ceil(duration / dt) + 2
    assert (n - 1) * dt >= duration * (1 - 1e-9)


def test_turbulence_sample_count():
    assert turbulence_samples(1.0, 0.01) == 102
    assert turbulence_samples(0.3, 0.1) == 5  # not 6 from 0.3 / 0.1 = 2.9999999999999996
    assert turbulence_samples(1.05, 0.1) == 13
    assert turbulence_samples(0.0, 0.1) == 2
    with pytest.raises(ValueError, match="dt_turb"):
        wind_width(1.0, 0.0)
    with pytest.raises(ValueError, match="duration"):
        wind_width(-1.0, 0.1)


def test_build_wind_validation():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="wind"):
        build_wind({"wind": [0.0, 70.0, 0.0]}, rng, 1.0, 0.01, 25.0)
    with pytest.raises(ValueError, match="half_length"):
        build_wind(
            {"wind": [0, 0, 0], "gust": {"peak": [1, 0, 0], "start": 0, "half_length": 0}},
            rng,
            1.0,
            0.01,
            25.0,
        )
    with pytest.raises(ValueError, match="airspeed"):
        build_wind({"wind": [0, 0, 0]}, rng, 1.0, 0.01, 0.0)
    with pytest.raises(ValueError, match="altitude"):
        build_wind({"wind": [0, 0, 0], "turbulence": {"w20": 5, "altitude": 0.5}}, rng, 1, 0.01, 25)


@pytest.mark.parametrize("gust, turbulence", [(False, False), (True, False), (True, True)])
def test_build_wind_into_out_is_the_new_array(gust, turbulence):
    """``out=`` (a batch's row, garbage before) gets what a new array gets, and is returned."""
    scen = WindDistribution(gust=gust, turbulence=turbulence).sample(np.random.default_rng(5))
    new = build_wind(scen, np.random.default_rng(6), 1.0, 0.01, 25.0)
    out = np.full(wind_width(1.0, 0.01), 1e6)
    got = build_wind(scen, np.random.default_rng(6), 1.0, 0.01, 25.0, out)
    assert got is out
    np.testing.assert_array_equal(out, new)


def test_build_wind_refuses_a_wrong_out_and_a_bad_wind_leaves_out_alone():
    scen = {"wind": [1.0, 0.0, 0.0]}
    rng = np.random.default_rng(0)
    n = wind_width(1.0, 0.01)
    for out in (np.zeros(n - 1), np.zeros((1, n)), np.zeros(n, dtype=np.float32)):
        with pytest.raises(ValueError, match=rf"out must be a float64 array of shape \({n},\)"):
            build_wind(scen, rng, 1.0, 0.01, 25.0, out)
    out = np.full(n, 7.0)
    for bad in (
        {"wind": [0.0, 70.0, 0.0]},
        {"wind": [0, 0, 0], "turbulence": {"w20": 5, "altitude": 0.5}},
    ):
        with pytest.raises(ValueError):
            build_wind(bad, rng, 1.0, 0.01, 25.0, out)
        np.testing.assert_array_equal(out, 7.0)


# ---- gust_spec and validate_wind_vector --------------------------------------------------------


def test_gust_spec_returns_wind_vector_tuple():
    peak, x0, dm = gust_spec([1, 2, 3], 4, 5)
    assert isinstance(peak, np.ndarray) and peak.shape == (3,)
    assert (x0, dm) == (4.0, 5.0) and isinstance(x0, float)


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (([1, 2], 0.0, 5.0), "peak"),
        (([1, np.nan, 0], 0.0, 5.0), "peak"),
        (([100, 0, 0], 0.0, 5.0), "peak"),
        (([1, 2, 3], np.inf, 5.0), "start"),
        (([1, 2, 3], 0.0, 0.0), "half_length"),
        (([1, 2, 3], 0.0, -3.0), "half_length"),
        (([1, 2, 3], 0.0, np.nan), "half_length"),
    ],
)
def test_gust_spec_validation(args, field):
    with pytest.raises(ValueError, match=field):
        gust_spec(*args)


def test_validate_wind_vector():
    np.testing.assert_array_equal(validate_wind_vector([1, -60, 60]), [1.0, -60.0, 60.0])
    for bad in ([1, 2], [[1, 2, 3]], [0, 0, np.nan], [0, 60.5, 0], [-61, 0, 0], "abc", None):
        with pytest.raises(ValueError, match=r"wind .*\[-60, 60\] m/s"):
            validate_wind_vector(bad)


# ---- WindDistribution --------------------------------------------------------------------------


def test_default_distribution_has_no_gust_or_turbulence():
    rng = np.random.default_rng(0)
    for _ in range(50):
        s = WindDistribution().sample(rng)
        assert s["gust"] is None and s["turbulence"] is None
        assert -15 <= s["wind"][0] <= 15 and -18 <= s["wind"][1] <= 18 and s["wind"][2] == 0.0


def test_samples_lie_in_their_ranges():
    dist = WindDistribution(
        backwind=(-3.0, 5.0),
        sidewind=(2.0, 9.0),
        vertical=(-1.0, 1.5),
        gust=True,
        gust_peak=(1.0, 4.0),
        gust_start=(-2.0, 6.0),
        gust_half_length=(3.0, 8.0),
        turbulence=True,
        turbulence_w20=(2.0, 11.0),
        turbulence_altitude=(20.0, 80.0),
    )
    rng = np.random.default_rng(7)
    S = [dist.sample(rng) for _ in range(2000)]
    wind_ = np.array([s["wind"] for s in S])
    for j, (lo, hi) in enumerate([dist.backwind, dist.sidewind, dist.vertical]):
        assert lo <= wind_[:, j].min() and wind_[:, j].max() <= hi
        assert wind_[:, j].max() - wind_[:, j].min() > 0.95 * (hi - lo)  # spans the range
    peaks = np.array([s["gust"]["peak"] for s in S])
    mag = np.linalg.norm(peaks, axis=1)
    assert np.all(peaks[:, 2] == 0.0) and 1.0 <= mag.min() and mag.max() <= 4.0
    heading = np.arctan2(peaks[:, 1], peaks[:, 0])
    assert np.histogram(heading, bins=4, range=(-np.pi, np.pi))[0].min() > 400  # all directions
    for key, (lo, hi) in [("start", dist.gust_start), ("half_length", dist.gust_half_length)]:
        v = np.array([s["gust"][key] for s in S])
        assert lo <= v.min() and v.max() <= hi
    for key, (lo, hi) in [("w20", dist.turbulence_w20), ("altitude", dist.turbulence_altitude)]:
        v = np.array([s["turbulence"][key] for s in S])
        assert lo <= v.min() and v.max() <= hi
    s = S[0]
    assert isinstance(s["gust"]["start"], float) and isinstance(s["turbulence"]["w20"], float)


def test_sample_deterministic_and_flags_do_not_shift_the_mean_wind():
    a = WindDistribution().sample(np.random.default_rng(9))
    b = WindDistribution(gust=True, turbulence=True).sample(np.random.default_rng(9))
    c = WindDistribution().sample(np.random.default_rng(9))
    np.testing.assert_array_equal(a["wind"], b["wind"])
    np.testing.assert_array_equal(a["wind"], c["wind"])
    rng1, rng2 = np.random.default_rng(4), np.random.default_rng(4)
    d = WindDistribution(gust=True)
    for _ in range(5):
        x, y = d.sample(rng1), d.sample(rng2)
        np.testing.assert_array_equal(x["gust"]["peak"], y["gust"]["peak"])


def test_gust_probability():
    rng = np.random.default_rng(0)
    half = [WindDistribution(gust=True, gust_probability=0.5).sample(rng) for _ in range(2000)]
    frac = np.mean([s["gust"] is not None for s in half])
    assert 0.45 < frac < 0.55  # binomial standard error 0.011
    never = WindDistribution(gust=True, gust_probability=0.0)
    assert all(never.sample(rng)["gust"] is None for _ in range(200))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"sidewind": (-70.0, 0.0)},
            "WindDistribution.sidewind must satisfy -60 <= lo <= hi <= 60",
        ),
        ({"sidewind": (5.0, 1.0)}, "WindDistribution.sidewind"),
        ({"sidewind": (0.0, np.nan)}, "WindDistribution.sidewind"),
        ({"backwind": (0.0, 61.0)}, "WindDistribution.backwind must satisfy -60 <= lo"),
        ({"backwind": 3.0}, "WindDistribution.backwind"),
        ({"vertical": (-1.0, np.inf)}, "WindDistribution.vertical must satisfy -60"),
        ({"gust_peak": (-1.0, 2.0)}, "WindDistribution.gust_peak must satisfy 0 <= lo"),
        ({"gust_start": (0.0, 2e3)}, "WindDistribution.gust_start must satisfy -1000"),
        ({"gust_half_length": (0.0, 5.0)}, "WindDistribution.gust_half_length must satisfy 0 < lo"),
        (
            {"gust_probability": 1.5},
            r"WindDistribution.gust_probability must be a finite number in \[0, 1\]",
        ),
        ({"gust_probability": np.nan}, "WindDistribution.gust_probability"),
        ({"turbulence_w20": (0.0, 80.0)}, "WindDistribution.turbulence_w20 must satisfy 0 <= lo"),
        ({"turbulence_altitude": (1.0, 50.0)}, "WindDistribution.turbulence_altitude must"),
        ({"turbulence_altitude": (50.0, 400.0)}, "WindDistribution.turbulence_altitude .*304.8"),
        ({"gust": 1}, "WindDistribution.gust must be True or False, got 1"),
        ({"turbulence": "yes"}, "WindDistribution.turbulence must be True or False"),
        ({"sidewind": ("1", "2")}, "WindDistribution.sidewind must satisfy .*got \\('1', '2'\\)"),
        ({"sidewind": (True, 2.0)}, "WindDistribution.sidewind must satisfy"),
        ({"gust_probability": True}, "WindDistribution.gust_probability must be a finite number"),
    ],
)
def test_distribution_validation_names_the_field(kwargs, message):
    with pytest.raises(ValueError, match=message):
        WindDistribution(**kwargs)


def test_distribution_is_frozen_and_normalised():
    d = WindDistribution(sidewind=[-1, 2])
    assert d.sidewind == (-1.0, 2.0)
    with pytest.raises(AttributeError):
        d.sidewind = (0.0, 0.0)


# ---- pluggable components, each with its own child stream --------------------------------------
def test_streams_are_the_children_of_the_episode_seed_sequence():
    streams = wind.EpisodeStreams(np.random.default_rng(11))
    kids = np.random.SeedSequence(streams.entropy).spawn(5)
    for k in range(5):
        a = streams.generator(k).random(4)
        np.testing.assert_array_equal(a, np.random.default_rng(kids[k]).random(4))
    # one draw from the episode generator, whatever the components
    rng = np.random.default_rng(11)
    rng.integers(0, 2**63)
    after = np.random.default_rng(11)
    WindDistribution(gust=True, turbulence=True).sample(after)
    assert rng.random() == after.random()


def test_a_new_component_shifts_no_existing_scenario():
    dist = WindDistribution(gust=True, turbulence=True)
    before = [dist.sample(np.random.default_rng(s)) for s in range(20)]

    @wind.wind_component
    class Updraft(wind.WindComponent):
        key = "updraft"
        stream = 99

        def draw(self, dist, rng):
            return float(rng.uniform(0.0, 2.0))

    try:
        after = [dist.sample(np.random.default_rng(s)) for s in range(20)]
        with pytest.raises(ValueError, match="stream 99 is not a free integer"):

            @wind.wind_component
            class Clash(wind.WindComponent):
                key = "clash"
                stream = 99

    finally:
        wind.WIND_COMPONENTS[:] = [c for c in wind.WIND_COMPONENTS if c.key != "updraft"]
    for b, a in zip(before, after, strict=True):
        np.testing.assert_array_equal(a["wind"], b["wind"])
        np.testing.assert_array_equal(a["gust"]["peak"], b["gust"]["peak"])
        assert a["turbulence"] == b["turbulence"] and 0.0 <= a["updraft"] <= 2.0
    assert {"wind", "gust", "turbulence"} == set(dist.sample(np.random.default_rng(0)))


def test_gust_and_turbulence_flags_shift_no_other_component():
    plain = WindDistribution(turbulence=True).sample(np.random.default_rng(5))
    gusty = WindDistribution(gust=True, turbulence=True).sample(np.random.default_rng(5))
    np.testing.assert_array_equal(plain["wind"], gusty["wind"])
    assert plain["turbulence"] == gusty["turbulence"] and plain["gust"] is None
