"""The truth model against its source, MSS ``navalvessel.m`` run in GNU Octave.

``data/navalvessel_octave.json`` holds trajectories of ``navalvessel.m`` (Marine Systems
Simulator, run unchanged) under prescribed external sway force, roll and yaw moments,
integrated by a fixed-step RK4; ``tools/octave/navalvessel_reference.m`` made it (see
``tools/octave/README.md``). These tests need no Octave: they read the file, rebuild the
force histories from its metadata, drive :func:`~coursekeeper.ship.truth.truth_rates`
with them (rudder at zero: the source has none, the forces are external) and integrate
the same way (RK4, same step, forces at the same stage times).

The measure of agreement: for ``v``, ``p``, ``r`` and ``phi`` the RMS of the difference
over the RMS of the reference signal; for ``u``, which stays near 8 m/s, the RMS of the
difference over the reference's range (max - min).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from coursekeeper.numerics.rk4 import rk4_step
from coursekeeper.ship.truth import (
    T_K_PHI,
    T_N_PHI_UPHI,
    T_N_PHI_UV,
    FourDofVessel,
    truth_rates,
)
from coursekeeper.ship.vessel import NAVAL_VESSEL

DATA = json.loads((Path(__file__).parent / "data" / "navalvessel_octave.json").read_text())
META = DATA["meta"]
STATES = ("u", "v", "p", "r", "phi")
MODEL = FourDofVessel(vessel=NAVAL_VESSEL.with_speed(META["initial_state"][0]))
TOLERANCE = 0.025


def forces(t):
    """External ``[Y, K, N]`` (N, N m, N m) at the times ``t`` (s), from the file's forcing."""
    t = np.asarray(t, dtype=float)
    total = np.zeros((3, *t.shape))
    for c in META["forcing"]:
        if c["shape"] == "ramps":
            knots = c["knots_s"]
            inside = (t >= knots[0]) & (t <= knots[-1])
            shape = np.where(inside, np.interp(t, knots, c["values"]), 0.0)
        elif c["shape"] == "step":
            shape = ((t >= c["t_on_s"]) & (t < c["t_off_s"])).astype(float)
        elif c["shape"] == "sine":
            on = (t >= c["t_on_s"]) & (t < c["t_off_s"])
            shape = np.where(on, np.sin(c["omega_rad_s"] * (t - c["t_on_s"]) + c["phase_rad"]),
                             0.0)
        else:
            raise AssertionError(f"unknown forcing shape {c['shape']!r}")
        total += np.multiply.outer(np.asarray(c["amplitude"], dtype=float), shape)
    return total


def _variants():
    """Parameter columns: the model; the model as the source codes it; the old K_phi."""
    q = np.array(MODEL.kernel_params())
    old = q.copy()
    old[T_K_PHI] += 0.776 * MODEL.vessel.mass * MODEL.vessel.g  # the unused Kb of the source
    return np.stack([q, MODEL.with_source_yaw_heel_coding().kernel_params(), old], axis=1)


def _integrate():
    q = _variants()
    h, every = META["step_s"], META["store_every"]
    n = round(META["duration_s"] / h)
    t_grid = np.arange(n + 1) * h
    f_grid, f_half = forces(t_grid), forces(t_grid[:-1] + 0.5 * h)

    def rates(t, y, y_w, k_w, n_w):
        out = truth_rates(*(y[:, i] for i in range(6)), 0.0, y_w, k_w, n_w, q)
        return np.stack(np.broadcast_arrays(*out), axis=-1)

    y = np.zeros((q.shape[1], 8))
    y[:, :6] = META["initial_state"]
    kept = [y.copy()]
    for k in range(n):
        stages = (tuple(f_grid[:, k]), tuple(f_half[:, k]), tuple(f_grid[:, k + 1]))
        y = rk4_step(rates, k * h, y, h, stages)
        if (k + 1) % every == 0:
            kept.append(y.copy())
    return np.array(kept)  # (samples, variants, 8)


@pytest.fixture(scope="module")
def runs():
    return _integrate()


def errors(x):
    """Normalised RMS errors of the states ``x`` (samples, 8) against the reference."""
    out = {}
    for i, name in enumerate(STATES):
        ref = np.asarray(DATA[name])
        scale = np.ptp(ref) if name == "u" else np.sqrt(np.mean(ref**2))
        out[name] = float(np.sqrt(np.mean((x[:, i] - ref) ** 2)) / scale)
    return out


def test_the_file_is_what_its_metadata_says():
    t = np.asarray(DATA["t"])
    assert len(t) == DATA["n_samples"] == round(META["duration_s"] / META["step_s"]
                                                 / META["store_every"]) + 1
    np.testing.assert_allclose(t, np.arange(len(t)) * META["step_s"] * META["store_every"],
                               atol=1e-9)
    # the forcing rebuilt here is the one the script applied (stored to 9 digits)
    stored = np.array([DATA["Y"], DATA["K"], DATA["N"]])
    np.testing.assert_allclose(forces(t), stored, rtol=0, atol=1e-8 * np.max(np.abs(stored)))
    # the surge thrust is this model's: the one that holds the initial speed
    assert META["thrust_N"] == pytest.approx(MODEL.thrust, rel=1e-12)
    assert META["initial_state"] == [MODEL.vessel.speed, 0, 0, 0, 0, 0]
    # the run really exercises roll, sway and a turn (a test of nothing cannot fail)
    assert np.sqrt(np.mean(np.square(DATA["phi"]))) > np.deg2rad(2.0)
    assert np.ptp(DATA["u"]) > 0.5 and np.max(np.abs(DATA["r"])) > np.deg2rad(1.0)


@pytest.mark.slow
def test_truth_model_as_the_source_codes_it_equals_navalvessel(runs):
    """With the yaw heel term as navalvessel.m codes it (``phi |u phi|``,
    :meth:`FourDofVessel.with_source_yaw_heel_coding`) the model is the source: every state
    agrees to the file's 9 digits and the rounding of two RK4s (the 2.5 % of the issue with
    four orders of magnitude to spare)."""
    coded = MODEL.with_source_yaw_heel_coding()
    assert coded.params[T_N_PHI_UV] == 0.0 and coded.params[T_N_PHI_UPHI] == MODEL.N_phi_uv
    assert coded.with_source_yaw_heel_coding() == coded  # moving it twice moves nothing
    err = errors(runs[:, 1])
    assert all(e < TOLERANCE for e in err.values()), err
    assert all(e < 1e-6 for e in err.values()), err


@pytest.mark.slow
def test_truth_model_matches_navalvessel_within_the_issue_tolerance(runs):
    """The model as named (``N_phi|uv| phi |u v|``, the default) against the source as
    coded: within 2.5 % in u, v, p and phi; yaw rate within 5 %, the whole gap being the
    yaw heel term (the previous test removes it, docs/physics.md says why the default keeps
    the name's reading)."""
    err = errors(runs[:, 0])
    assert all(err[name] < TOLERANCE for name in ("u", "v", "p", "phi")), err
    assert err["r"] < 2 * TOLERANCE, err


@pytest.mark.slow
def test_the_old_unused_k_phi_term_fails_the_comparison(runs):
    """Adding the source's unused ``Kb = 0.776 m g`` (the old model) softens roll 3.4 times:
    roll and roll rate miss the reference by more than their own size, every state by more
    than 2.5 %."""
    err = errors(runs[:, 2])
    assert all(e > TOLERANCE for e in err.values()), err
    assert err["phi"] > 1.0 and err["p"] > 1.0, err
