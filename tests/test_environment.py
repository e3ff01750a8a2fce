"""Environment: ocean current, wind and JONSWAP waves.

The loads are checked against independent numpy formulas written here from Fossen (2021, Ch. 10)
and the CyberShip II model (``shared/paper/cybership2.md``), not from the Rust code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import usvcore
from scipy import integrate, signal
from usvcore import ConfigurationError, Current, Environment, Waves, Wind, WindCoefficients
from usvcore.trajectory import Line, SegmentTrajectory

# ------------------------------------------------------------------------------------------
# An independent CyberShip II model: (4), (5) and the nonlinear damping of cybership2.md
# ------------------------------------------------------------------------------------------
M_CS2 = np.array([[25.8, 0.0, 0.0], [0.0, 33.8, 1.0948], [0.0, 1.0948, 2.76]])


def coriolis_cs2(nu: np.ndarray) -> np.ndarray:
    u, v, r = nu
    a = M_CS2[1, 1] * v + M_CS2[1, 2] * r
    b = M_CS2[0, 0] * u
    return np.array([[0, 0, -a], [0, 0, b], [a, -b, 0]])


def damping_cs2(nu: np.ndarray) -> np.ndarray:
    u, v, r = np.abs(nu[0]), np.abs(nu[1]), np.abs(nu[2])
    d11 = 0.72253 + 1.32742 * u + 5.86643 * nu[0] ** 2
    d22 = 0.88965 + 36.47287 * v + 0.805 * r
    d23 = 7.250 + 0.845 * v + 3.450 * r
    d32 = -0.03130 - 3.95645 * v - 0.130 * r
    d33 = 1.900 - 0.080 * v + 0.750 * r
    return np.array([[d11, 0, 0], [0, d22, d23], [0, d32, d33]])


def hydro(nu: np.ndarray) -> np.ndarray:
    return (coriolis_cs2(nu) + damping_cs2(nu)) @ nu


def current_load(nu: np.ndarray, psi: float, speed: float, direction: float) -> np.ndarray:
    """The load a constant current puts on the hull, relative to the still-water model:
    (C(nu) + D(nu)) nu - (C(nu_r) + D(nu_r)) nu_r + M nu_c-dot, nu_c-dot = [r v_c, -r u_c, 0]."""
    nu_c = speed * np.array([math.cos(direction - psi), math.sin(direction - psi), 0.0])
    nu_r = nu - nu_c
    nu_c_dot = np.array([nu[2] * nu_c[1], -nu[2] * nu_c[0], 0.0])
    return hydro(nu) - hydro(nu_r) + M_CS2 @ nu_c_dot


def wind_load(nu: np.ndarray, psi: float, w: Wind) -> np.ndarray:
    """Fossen's wind load with uniform coefficients, written out."""
    u_rw = nu[0] - w.speed * math.cos(w.direction - psi)
    v_rw = nu[1] - w.speed * math.sin(w.direction - psi)
    gamma = -math.atan2(v_rw, u_rw)
    q = 0.5 * w.air_density * (u_rw**2 + v_rw**2)
    cx, cy, cn = float(w.coefficients.cx), float(w.coefficients.cy), float(w.coefficients.cn)
    return q * np.array(
        [
            -cx * math.cos(gamma) * w.frontal_area,
            cy * math.sin(gamma) * w.lateral_area,
            cn * math.sin(2 * gamma) * w.lateral_area * w.length,
        ]
    )


LINE = SegmentTrajectory(start=(0.0, 0.0, 0.3), speed=1.0, segments=[Line(120.0)], name="line")
CURRENT = Current(0.25, direction=2.0)
WIND = Wind(3.0, direction=-1.0)


@pytest.mark.parametrize(
    "sources", [(CURRENT,), (WIND,), (CURRENT, WIND)], ids=["current", "wind", "both"]
)
def test_observer_estimates_the_environmental_load_at_steady_state(sources) -> None:
    res = usvcore.simulate(
        LINE, "dobsmc", vessel="cybership2", disturbance=None, environment=sources
    )
    assert res.ok
    nu, psi = res.nu[-1], res.eta[-1, 2]
    # Steady state on the line: the vessel moves at (1, 0, 0) along psi_d = 0.3.
    np.testing.assert_allclose(nu, [1.0, 0.0, 0.0], atol=1e-6)
    assert abs(psi - 0.3) < 1e-6
    expect = np.zeros(3)
    if CURRENT in sources:
        expect += current_load(nu, psi, CURRENT.speed, CURRENT.direction)
    if WIND in sources:
        expect += wind_load(nu, psi, WIND)
    d_hat = res.disturbance_estimate[-1]
    assert np.linalg.norm(d_hat - expect) < 0.01 * np.linalg.norm(expect), (d_hat, expect)
    # The core's own record of the load agrees too.
    np.testing.assert_allclose(res.environment_load[-1], expect, rtol=1e-9, atol=1e-12)


def test_current_is_felt_through_relative_velocity() -> None:
    """The load recorded at t = 0 is the independent formula's; a current running with the
    vessel lowers the relative speed, so the damping, and pushes it forward."""
    res = usvcore.simulate(
        LINE,
        "pid",
        vessel="cybership2",
        disturbance=None,
        t_final=0.002,
        environment=Current(0.2, direction=0.3),
    )
    nu0 = np.array([1.0, 0.0, 0.0])
    # The first recorded load is evaluated at t = 0 on the initial state.
    np.testing.assert_allclose(
        res.environment_load[0], current_load(nu0, 0.3, 0.2, 0.3), rtol=1e-12
    )
    assert res.environment_load[0][0] > 0  # a following current pushes forward


# ------------------------------------------------------------------------------------------
# JONSWAP
# ------------------------------------------------------------------------------------------
def jonswap(w: np.ndarray, hs: float, tp: float, gamma: float) -> np.ndarray:
    """DNV-RP-C205 JONSWAP, written out independently of the core."""
    wp = 2 * np.pi / tp
    sigma = np.where(w <= wp, 0.07, 0.09)
    pm = 5 / 16 * hs**2 * wp**4 * w**-5.0 * np.exp(-1.25 * (wp / w) ** 4)
    return pm * gamma ** np.exp(-0.5 * ((w - wp) / (sigma * wp)) ** 2)


def target_moments(waves: Waves) -> tuple[float, float, float]:
    lo, hi = waves.omega_range
    f = lambda w, n: w**n * jonswap(np.array(w), waves.hs, waves.tp, waves.gamma)  # noqa: E731
    m = [
        integrate.quad(f, lo, hi, args=(n,), points=[2 * np.pi / waves.tp], limit=200)[0]
        for n in (0, 1, 2)
    ]
    scale = (waves.hs / 4) ** 2 / m[0]  # the core scales the realisation to 4 sqrt(m0) = Hs
    return m[0] * scale, m[1] * scale, m[2] * scale


def test_wave_elevation_spectrum_matches_jonswap_moments() -> None:
    waves = Waves(hs=0.05, tp=1.2, gamma=3.3, n_components=200)
    fs, duration = 20.0, 7200.0
    t = np.arange(0.0, duration, 1 / fs)
    zeta = waves.elevation(t, seed=3, x=1.0, y=-2.0)
    f, pxx = signal.welch(zeta, fs=fs, nperseg=2**14)
    w, s_w = 2 * np.pi * f, pxx / (2 * np.pi)
    m0, m1, m2 = (np.trapezoid(w**n * s_w, w) for n in (0, 1, 2))
    t0, t1, t2 = target_moments(waves)
    hs_sim = 4 * np.sqrt(np.var(zeta))
    # Sampling error of the variance over 7200 s with 200 lines is well below 1 %.
    assert abs(hs_sim / waves.hs - 1) < 0.01, hs_sim
    assert abs(4 * np.sqrt(m0) / waves.hs - 1) < 0.01
    assert abs((2 * np.pi * m0 / m1) / (2 * np.pi * t0 / t1) - 1) < 0.01  # mean period T_m01
    assert abs(np.sqrt(m0 / m2) / np.sqrt(t0 / t2) - 1) < 0.01  # zero-crossing period T_m02
    # Peak period: smooth the periodogram over the component spacing, then locate the peak.
    dw_lines = (waves.omega_range[1] - waves.omega_range[0]) / waves.n_components
    k = max(1, int(round(dw_lines / (w[1] - w[0]))))
    smooth = np.convolve(s_w, np.ones(3 * k) / (3 * k), mode="same")
    tp_sim = 2 * np.pi / w[np.argmax(smooth)]
    assert abs(tp_sim / waves.tp - 1) < 0.03, tp_sim


def test_elevation_is_the_sum_of_its_components_and_seeded() -> None:
    waves = Waves(hs=0.04, tp=1.0, direction=0.7, n_components=24)
    c = waves.components(seed=9)
    t = np.linspace(0.0, 30.0, 301)
    x, y = 2.0, 3.0
    xi = x * math.cos(0.7) + y * math.sin(0.7)
    by_hand = (
        c["amplitude"][None, :]
        * np.cos(c["omega"][None, :] * t[:, None] - c["k"][None, :] * xi + c["phase"][None, :])
    ).sum(axis=1)
    np.testing.assert_allclose(waves.elevation(t, seed=9, x=x, y=y), by_hand, atol=1e-13)
    np.testing.assert_allclose(c["k"], c["omega"] ** 2 / 9.81, rtol=1e-14)
    assert abs(4 * np.sqrt(0.5 * np.sum(c["amplitude"] ** 2)) - 0.04) < 1e-15
    np.testing.assert_array_equal(waves.elevation(t, seed=9), waves.elevation(t, seed=9))
    assert not np.array_equal(waves.elevation(t, seed=9), waves.elevation(t, seed=10))
    lo, hi = waves.omega_range
    assert np.all((c["omega"] >= lo) & (c["omega"] <= hi))


def test_seeded_runs_with_every_source_are_identical() -> None:
    env = Environment(
        current=Current(0.1, 1.0, speed_std=0.02, direction_std=0.1, speed_time_constant=5.0),
        wind=Wind(2.0, gust_std=0.5),
        waves=Waves(0.03, 1.1, direction=2.0),
    )
    kw = {
        "t_final": 5.0,
        "environment": env,
        "sampling": usvcore.SampledControl(0.005, noise_nu=0.01),
    }
    a = usvcore.simulate("SET1", "dobsmc", seed=5, **kw)
    b = usvcore.simulate("SET1", "dobsmc", seed=5, **kw)
    c = usvcore.simulate("SET1", "dobsmc", seed=6, **kw)
    for name in ("eta", "nu", "tau", "environment_load", "wave_elevation", "disturbance_estimate"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.wave_elevation, c.wave_elevation)
    # The run's elevation record is the wave field at the vessel's position.
    i = 1234
    zeta = env.waves.elevation([a.t[i]], seed=5, x=a.eta[i, 0], y=a.eta[i, 1])[0]
    assert abs(a.wave_elevation[i] - zeta) < 1e-14


def test_waves_disturb_tracking_and_the_observer_filters_their_load() -> None:
    """With an exact model, (23)-(25) make the estimate a first-order filter of the true lumped
    load whatever the controller does: d-hat-dot = L (d - d-hat), L = H^-1 M^-1. Integrating it in
    numpy from the recorded wave load reproduces the core's estimate."""
    calm = usvcore.simulate("SET1", "dobsmc", disturbance=None)
    rough = usvcore.simulate(
        "SET1", "dobsmc", disturbance=None, environment=Waves(0.04, 1.2, direction=1.0)
    )
    assert sum(rough.miac().values()) > 1.2 * sum(calm.miac().values())
    t, load = rough.t, rough.environment_load
    gain = np.linalg.inv(0.1309 * np.eye(3)) @ np.linalg.inv(usvcore.Vessel.paper().mass_matrix())
    d_hat = np.zeros_like(load)
    for i in range(len(t) - 1):  # Heun's method, load linear between samples
        h = t[i + 1] - t[i]
        k1 = gain @ (load[i] - d_hat[i])
        k2 = gain @ (load[i + 1] - (d_hat[i] + h * k1))
        d_hat[i + 1] = d_hat[i] + 0.5 * h * (k1 + k2)
    err = np.abs(d_hat - rough.disturbance_estimate).max()
    assert err < 1e-4 * np.abs(load).max(), err
    # ... and it is far from the load itself: the waves (about 5 rad/s) are above its bandwidth.
    assert np.abs(rough.disturbance_estimate - load).max() > 0.5 * np.abs(load).max()


def test_wind_coefficient_table_matches_uniform_form() -> None:
    g = np.linspace(-np.pi, np.pi, 361)
    uni = WindCoefficients.uniform(0.6, 0.9, 0.15)
    table = WindCoefficients.table(g, *uni.evaluate(g).T)
    a = usvcore.simulate("SET2", "pid", t_final=3.0, environment=Wind(2.5, 1.0, coefficients=uni))
    b = usvcore.simulate("SET2", "pid", t_final=3.0, environment=Wind(2.5, 1.0, coefficients=table))
    np.testing.assert_allclose(
        a.environment_load, b.environment_load, rtol=0, atol=2e-4 * np.abs(a.environment_load).max()
    )


@pytest.mark.parametrize(
    ("make", "exc", "pattern"),
    [
        (lambda: Current(-0.1), ConfigurationError, r"^current\.speed: must be >= 0"),
        (
            lambda: Current(0.1, speed_time_constant=0),
            ConfigurationError,
            r"^current\.speed_time_constant must be > 0, got 0$",
        ),
        (lambda: Wind(float("inf")), ConfigurationError, r"^wind\.speed must be finite, got inf$"),
        (lambda: Wind(1.0, coefficients="fossen"), TypeError, r"^wind\.coefficients: expected"),
        (
            lambda: WindCoefficients.table([0, 1], [0, 0], [0, 0], [0, 0]),
            ConfigurationError,
            r"must cover \[-pi, pi\]",
        ),
        (lambda: Waves(0.05, 0.0), ConfigurationError, r"^waves\.tp must be > 0, got 0$"),
        (
            lambda: Waves(0.05, 1.0, n_components=0),
            ConfigurationError,
            r"^waves\.n_components: must be in",
        ),
        (lambda: Waves(0.05, 1.0, omega_range=(3, 1)), ConfigurationError, r"^waves\.omega_range"),
        (lambda: Environment(current=WIND), TypeError, r"^environment\.current: expected"),
        (
            lambda: usvcore.simulate("SET1", "pid", environment=(CURRENT, CURRENT)),
            ConfigurationError,
            r"^environment: more than one current",
        ),
        (
            lambda: usvcore.simulate("SET1", "pid", environment="storm"),
            TypeError,
            r"^environment: expected",
        ),
    ],
)
def test_bad_environment(make, exc, pattern) -> None:
    with pytest.raises(exc, match=pattern):
        make()
