"""Control laws at hand-computed sample states (values worked out by hand from the equations)."""

import math

import numpy as np
import pytest

from ftctrl import controllers
from ftctrl.mathops import ARRAY, SCALAR

DT = 1e-4


def anftsmc():
    return controllers.get("anftsmc")()


def test_anftsmc_sliding_phase_hand_computed():
    # z1 = 1, z2 = 0.5, paper gains, d_hat = 0, t <= T1:
    # sigma = 1 + 1*1^2 + 0.1*0.5^(5/3)                                  (17)
    # u_eq  = -(1/(5/3*0.1)) 0.5^(1/3) (1 + 2*1*1^1) = -6*0.7937*3         (19)
    # u_sw  = -2 sigma - 0.5 sign(sigma)                                   (20)/(30)
    u0, u1, mem, (sigma,) = anftsmc().step(0.0, (3.0, 1.0, 0.5), (0.0, 0.0, 0.0), DT)
    assert u0 == 1.0  # A0, (10)
    assert sigma == pytest.approx(2.031498026247372, rel=1e-13)
    assert u1 == pytest.approx(-14.286609467713797 - 4.562996052494744, rel=1e-13)
    # (31)-(33), one forward-Euler step: dt*mu*|sigma|*|z2|^(beta1-1) [*|z1|], dt*mu2*|sigma|*|z2|^beta1
    assert mem[0] == pytest.approx(1.5101210043924813e-06, rel=1e-12)
    assert mem[1] == pytest.approx(1.279763563044476e-06, rel=1e-12)
    assert mem[2] == pytest.approx(6.39881781522238e-07, rel=1e-12)


def test_anftsmc_uses_estimates_in_switching_gain():
    c = anftsmc()
    _, u1a, _, (s,) = c.step(0.0, (0.0, 1.0, 0.5), (0.0, 0.0, 0.0), DT)
    _, u1b, _, _ = c.step(0.0, (0.0, 1.0, 0.5), (0.3, 0.2, 0.1), DT)
    # (30): extra -(d0 + d1|z1| + d2|z2|) sign(sigma) = -(0.3 + 0.2 + 0.05)
    assert u1b - u1a == pytest.approx(-(0.3 + 0.2 * 1.0 + 0.1 * 0.5), rel=1e-12)


def test_after_switch_fixed_time_law_and_K2():
    c = anftsmc()
    u0, u1, mem, (sigma,) = c.step(4.5, (2.0, 0.3, -0.2), (0.1, 0.2, 0.3), DT)
    # (10): -0.78*2^1.2 - 0.78*2^0.3 - 3
    assert u0 == pytest.approx(-5.752262076204409, rel=1e-13)
    assert u1 == 1.0  # (41): -K2 sign(z2), K2 = 1, z2 < 0
    assert mem == (0.1, 0.2, 0.3)  # estimates frozen after T1 (our reading)
    assert math.isnan(sigma)


@pytest.mark.parametrize("name", ["anftsmc", "nftsmc", "defoort2016"])
@pytest.mark.parametrize("t", [0.0, 5.0])
def test_origin_is_an_equilibrium_of_the_law(name, t):
    c = controllers.get(name)()
    u0, u1, mem, _ = c.step(t, (0.0, 0.0, 0.0), c.initial_memory(), DT)
    assert u1 == 0.0  # sign(0) = 0, sig(0)^p = 0
    assert u0 == (c.gains.A0 if t <= 4.0 else 0.0)
    assert mem == c.initial_memory()  # |sigma| = 0: no adaptation


def test_nftsmc_known_bounds():
    c = controllers.get("nftsmc")()
    _, u1, _, (sigma,) = c.step(0.0, (3.0, 1.0, 0.5), (), DT)
    # same as ANFTSMC with d_hat = (0.8, 0, 0): one extra -0.8 sign(sigma)
    assert u1 == pytest.approx(-18.84960552020854 - 0.8, rel=1e-13)


def test_defoort_hand_computed():
    c = controllers.get("defoort2016")()
    # s = 0.5 + sig(0.5^2 + 4.2*1 + 4.2*1^3)^0.5 = 0.5 + sqrt(8.65)
    # tau1 = -(4.2 + 2*0.3 + 3*4.2*1^2)/2 sign(s) - sig(2.1 s + 2.1 s^3)^0.5
    u0, u1, _, (s,) = c.step(1.0, (2.0, 1.0, 0.5), (), DT)
    assert u0 == 1.0
    assert s == pytest.approx(3.4410882339705484, rel=1e-13)
    assert u1 == pytest.approx(-18.332931383017154, rel=1e-13)
    u0, u1, _, _ = c.step(5.0, (2.0, 1.0, -0.5), (), DT)
    assert u0 == pytest.approx(-0.78 * 4.0 - 0.88, rel=1e-13)  # (45)
    assert u1 == pytest.approx(0.3, rel=1e-13)  # (46), -v_i sign(eps2)


def test_defoort_eps_squared_reading_is_selectable():
    cls = controllers.get("defoort2016")
    a = cls.from_preset("paper")
    b = cls.from_preset("paper", eps_squared="eps2")
    z = (0.0, 2.0, 0.5)
    _, ua, _, (s,) = a.step(0.0, z, (), DT)
    _, ub, _, _ = b.step(0.0, z, (), DT)
    # only the 3 mu2 eps^2 / 2 term differs: eps1^2 = 4 vs eps2^2 = 0.25
    assert ua - ub == pytest.approx(-(3 * 4.2 * (4.0 - 0.25)) / 2 * np.sign(s), rel=1e-12)


def test_near_singularity_outputs_are_finite():
    for name in controllers.names():
        c = controllers.get(name)()
        for theta in (math.pi / 2 - 1e-6, -math.pi / 2 + 1e-6):
            z2 = math.tan(theta)
            for t in (0.0, 5.0):
                u0, u1, mem, sig = c.step(t, (1.0, -1.0, z2), c.initial_memory(), DT)
                assert math.isfinite(u0) and math.isfinite(u1)
                assert all(math.isfinite(m) for m in mem)


def test_boundary_layer_variant_is_continuous_and_off_in_paper():
    cls = controllers.get("anftsmc")
    assert cls.presets["paper"].boundary_layer == 0.0
    bl = cls.from_preset("boundary_layer")
    # just above and below z0 = 0 after T1: sign() jumps by 2*c2, sat() by ~0
    up = bl.step(5.0, (1e-9, 0.0, 0.0), bl.initial_memory(), DT)[0]
    dn = bl.step(5.0, (-1e-9, 0.0, 0.0), bl.initial_memory(), DT)[0]
    assert abs(up - dn) < 1e-2  # only the continuous c1 |z0|^0.3 term remains
    paper = cls()
    up = paper.step(5.0, (1e-9, 0.0, 0.0), paper.initial_memory(), DT)[0]
    dn = paper.step(5.0, (-1e-9, 0.0, 0.0), paper.initial_memory(), DT)[0]
    assert abs(up - dn) == pytest.approx(2 * 3.0, rel=1e-3)


@pytest.mark.parametrize("name", ["anftsmc", "nftsmc", "defoort2016"])
def test_scalar_path_equals_batched_path(name):
    rng = np.random.default_rng(0)
    c = controllers.get(name)()
    z = rng.normal(scale=3.0, size=(64, 3))
    z[0] = 0.0  # exactly at the origin
    z[1, 1:] = 0.0
    z[2, 2] = math.tan(math.pi / 2 - 1e-6)  # near the singularity
    z[3, 2] = -math.tan(math.pi / 2 - 1e-6)
    z[4] = [1e-12, -1e-12, 1e-12]  # sig(x)^p around 0
    mem = tuple(np.abs(rng.normal(size=64)) for _ in c.memory_names)
    for t in (0.0, 3.9999, 4.0001, 8.0):
        u0b, u1b, memb, sigb = c.step_batch(t, tuple(z.T), mem, DT)
        for i in range(64):
            u0, u1, m, s = c.step(t, tuple(z[i]), tuple(float(v[i]) for v in mem), DT)
            np.testing.assert_allclose([u0, u1], [np.broadcast_to(u0b, 64)[i], u1b[i]], rtol=1e-14, atol=0)
            np.testing.assert_allclose(m, [v[i] for v in memb], rtol=1e-14)
            np.testing.assert_allclose(s, [v[i] for v in sigb], rtol=1e-14)


def test_mathops_sign_and_sig_at_zero():
    for ops in (SCALAR, ARRAY):
        assert ops.sign(0.0) == 0.0
        assert ops.sign(-0.0) == 0.0
        assert ops.sig(0.0, 0.5) == 0.0
        assert ops.sig(-4.0, 0.5) == -2.0
        assert ops.sig(1e-300, 0.3) > 0.0
        assert math.isnan(ops.sign(float("nan")))


def test_paper_presets_hold_printed_values():
    g = controllers.get("anftsmc").presets["paper"]
    printed = dict(A0=1, alpha1=1.2, alpha2=0.3, c0=0.78, c1=0.78, c2=3, h1=2, h2=0.5, a=0.1, b=1, beta2=2)
    printed.update(mu0=0.0118, mu1=0.01, mu2=0.01, T1=4)
    for k, v in printed.items():
        assert getattr(g, k) == v, k
    assert g.beta1 == 5.0 / 3.0
    d = controllers.get("defoort2016").presets["paper"]
    printed = dict(kappa_mu1=0.78, zeta_mu1=0.78, kappa_mu2=0.1, mu1=4.2, mu2=4.2, mu3=2.1, mu4=2.1)
    printed.update(zeta_mu2=0.3, phi1=4.2, phi2=4.2, v_i=0.3)
    for k, v in printed.items():
        assert getattr(d, k) == v, k


def test_non_paper_presets_differ_only_where_documented():
    import dataclasses

    expected = {
        ("anftsmc", "tuned"): {"a", "h2"},
        ("anftsmc", "physics"): {"a", "h2", "h1", "boundary_layer"},
        ("anftsmc", "bench_tuned"): {"a", "h2", "h1", "boundary_layer", "T1", "K2"},  # ftctrl tune (docs/tune.md)
        ("nftsmc", "tuned"): {"a", "h2"},
        ("defoort2016", "tuned"): {"v_i"},
        ("anftsmc", "boundary_layer"): {"boundary_layer"},
        ("nftsmc", "boundary_layer"): {"boundary_layer"},
        ("defoort2016", "boundary_layer"): {"boundary_layer"},
        ("aicardi1995", "robot"): {"v_max", "omega_max"},
        ("aicardi1995", "robot_goal"): {"v_max", "omega_max", "goal_radius"},
        ("posq", "robot"): {"v_max", "omega_max"},
        ("aicardi1995_robust", "robust"): {"v_max", "omega_max"},  # against the default, unbounded
        ("aicardi1995_robust", "robust_nofilter"): {"v_max", "omega_max", "filter_tau"},
        ("aicardi1995_robust", "robust_wide"): {"v_max", "omega_max", "goal_radius"},
    }
    for name in controllers.names():
        cls = controllers.get(name)
        baselines = ("aicardi1995", "aicardi1995_robust", "astolfi1996", "posq")
        assert ("paper" in cls.presets) == (name not in baselines)  # no unverified "paper"
        paper = dataclasses.asdict(cls.presets[cls.default_preset])  # "paper" where the gains are published
        for preset in cls.presets:
            gains = cls.preset_gains(preset, envelope={"wheel_radius": 0.08, "track": 0.44, "wheel_speed_limit": 20.0})
            diff = {k for k, v in dataclasses.asdict(gains).items() if paper[k] != v}
            assert diff == expected.get((name, preset), set()), (name, preset, diff)


def _sliding_phase_as_printed(g, z0, z1, z2, mem, dt, ops):
    """ANFTSMC for t <= T1 as the law read before its shared powers and skipped factors of 1.0:
    (17), (19)-(20) with Ops.sig and every factor, (31)-(33) each with its own power."""
    d0h, d1h, d2h = mem
    az1, az2 = abs(z1), abs(z2)
    sigma = z1 + g.b * ops.sig(z1, g.beta2) + g.a * ops.sig(g.A0 * z2, g.beta1)
    u_eq = -(1.0 / (g.beta1 * g.a)) * ops.power(az2, 2.0 - g.beta1)
    u_eq = u_eq * (1.0 + g.beta2 * g.b * ops.power(az1, g.beta2 - 1.0)) * ops.sign(z2)
    u_eq = u_eq * abs(g.A0) ** (1.0 - g.beta1)
    u_sw = -g.h1 * sigma - (d0h + d1h * az1 + d2h * az2 + g.h2) * ops.switch(sigma, g.boundary_layer)
    u_sw = u_sw * (1.0 if g.A0 > 0.0 else -1.0)
    kA = abs(g.A0) ** g.beta1
    w = abs(sigma) * ops.power(az2, g.beta1 - 1.0) * kA
    mem = (d0h + dt * g.mu0 * w, d1h + dt * g.mu1 * w * az1, d2h + dt * g.mu2 * abs(sigma) * ops.power(az2, g.beta1) * kA)
    return g.A0, u_sw + u_eq, mem, sigma


@pytest.mark.parametrize("preset", ["paper", "boundary_layer"])
@pytest.mark.parametrize("A0", [1.0, -1.0, 0.7, 1.3, -0.4])
@pytest.mark.parametrize("ops", [SCALAR, ARRAY], ids=["scalar", "array"])
def test_anftsmc_sliding_phase_is_the_printed_law_bit_for_bit(preset, A0, ops):
    # the law shares |A0 Z2|^beta1 with (33) where |A0| = 1, |Z1| and |sigma| between its terms, and
    # skips its factors of exactly 1.0 (|A0|^(1 - beta1), sign(A0), |A0|^beta1 for |A0| = 1): the same bits
    import dataclasses

    c = controllers.get("anftsmc")(dataclasses.replace(controllers.get("anftsmc").presets[preset], A0=A0))
    g = c.gains
    rng = np.random.default_rng(int(abs(A0) * 10) + 7)
    z = rng.normal(scale=3.0, size=(200, 3)) * 10.0 ** rng.integers(-6, 2, size=(200, 3))
    z[0], z[1, 1:] = 0.0, -0.0
    mem = np.abs(rng.normal(size=(200, 3)))
    cases = [(tuple(z.T), tuple(mem.T))] if ops is ARRAY else [(tuple(z[i]), tuple(mem[i])) for i in range(200)]
    for zi, mi in cases:
        got = c.law(1.0, *zi, mi, DT, ops)
        ref = _sliding_phase_as_printed(g, *zi, mi, DT, ops)
        assert got[0] == ref[0] and np.array_equal(got[1], ref[1]) and np.array_equal(got[3][0], ref[3])
        assert all(np.array_equal(a, b) for a, b in zip(got[2], ref[2]))


@pytest.mark.parametrize("boundary_layer", [0.0, 0.05])
@pytest.mark.parametrize("ops", [SCALAR, ARRAY], ids=["scalar", "array"])
def test_fixed_time_u0_is_the_printed_law_bit_for_bit(boundary_layer, ops):
    # (10)/(40) with |Z0| and sign(Z0) computed once: the same bits as with Ops.sig and Ops.switch
    import dataclasses

    from ftctrl.controllers.nftsmc import fixed_time_u0

    g = dataclasses.replace(controllers.get("anftsmc").presets["paper"], boundary_layer=boundary_layer)
    rng = np.random.default_rng(11)
    z0 = rng.normal(scale=3.0, size=300) * 10.0 ** rng.integers(-8, 2, size=300)
    z0[:3] = (0.0, -0.0, 1e-300)
    cases = [z0] if ops is ARRAY else list(z0)
    for z in cases:
        ref = -g.c0 * ops.sig(z, g.alpha1) - g.c1 * ops.sig(z, g.alpha2) - g.c2 * ops.switch(z, g.boundary_layer)
        assert np.array_equal(fixed_time_u0(g, z, ops), ref)
