"""Performance metrics of a course-keeping run.

All integrals use the trapezoidal rule on the stored samples. Costs are in SI
(rad^2 s); the ``_deg`` metrics are in degrees for people.

* ``yaw_cost`` = integral of ``e^2 dt`` with ``e = wrap(psi - psi_d)``, rad^2 s
  (the heading part of the paper's Table 1),
* ``rudder_cost`` = integral of ``delta^2 dt`` (applied rudder), rad^2 s,
* RMS and max of heading error and rudder, the fraction of time on the stops,
  the rudder travel (total angle swept), and
* ``ndo_error_fraction`` = mean |d - d_hat| / mean |d| where an estimate exists,
* for a heading change: rise time (10 % to 90 %), overshoot (% of the change) and
  settling time (last entry into a band of 2 % of the change, at least 0.5 deg).

:func:`compute_metrics` works on stored samples; the batch engine accumulates the
same sums while it runs (every step a sample) and both finish through
:func:`metrics_from_sums`, so a batch ship and the single run with ``output_dt = dt``
agree to rounding.
"""

from __future__ import annotations

import numpy as np

from .units import rad2deg

SAT_TOLERANCE = 1e-9
"""A rudder counts as on its stop at ``|delta| >= max_angle (1 - SAT_TOLERANCE)``."""


def _trapezoid(y, t):
    return float(np.trapezoid(y, t)) if hasattr(np, "trapezoid") else float(np.trapz(y, t))


def step_response_metrics(t, psi, psi_start: float, psi_target: float) -> dict:
    """Rise time (s), overshoot (% of the change) and settling time (s) of a heading change.

    Parameters
    ----------
    t : ndarray
        Times, s.
    psi : ndarray
        Heading, rad (unwrapped around the manoeuvre).
    psi_start, psi_target : float
        Heading before and after the change, rad.
    """
    change = psi_target - psi_start
    if change == 0.0:
        raise ValueError("step_change must be non-zero for step-response metrics, got 0.0")
    progress = (np.asarray(psi) - psi_start) / change  # 0 -> 1
    def first_time(level):
        idx = np.flatnonzero(progress >= level)
        return float(t[idx[0]]) if idx.size else float("nan")
    band = max(0.02 * abs(change), np.deg2rad(0.5))
    outside = np.flatnonzero(np.abs(np.asarray(psi) - psi_target) > band)
    if outside.size == 0:
        settling = float(t[0])
    elif outside[-1] == len(t) - 1:
        settling = float("nan")
    else:
        settling = float(t[outside[-1] + 1])
    return {
        "rise_time_s": first_time(0.9) - first_time(0.1),
        "overshoot_pct": float(max(0.0, (progress.max() - 1.0) * 100.0)),
        "settling_time_s": settling,
    }


BASE_METRICS = ("yaw_cost", "rudder_cost", "psi_rms_deg", "psi_max_deg", "delta_rms_deg",
                "delta_max_deg", "saturated_fraction", "rudder_travel_deg")
"""Metrics of every run; ``ndo_error_fraction`` is added where an NDO estimate exists."""


def metrics_from_sums(*, yaw_cost, rudder_cost, duration, max_abs_error, max_abs_delta,
                      saturated_fraction, travel, mean_abs_error=None, mean_abs_d=None) -> dict:
    """Finish the metrics from integrals, extremes and means (scalars or arrays of ships).

    Parameters
    ----------
    yaw_cost, rudder_cost : float or ndarray
        Trapezoid integrals of ``e^2`` and ``delta^2``, rad^2 s.
    duration : float
        Length of the run, s.
    max_abs_error, max_abs_delta : float or ndarray
        Largest ``|e|`` and ``|delta|``, rad.
    saturated_fraction : float or ndarray
        Fraction of samples on the stops.
    travel : float or ndarray
        Sum of ``|delta_k+1 - delta_k|``, rad.
    mean_abs_error, mean_abs_d : float or ndarray, optional
        Means of ``|d - d_hat|`` and ``|d|``, N m (for ``ndo_error_fraction``).

    Returns
    -------
    dict of str to float or ndarray
    """
    out = {
        "yaw_cost": yaw_cost,
        "rudder_cost": rudder_cost,
        "psi_rms_deg": rad2deg(np.sqrt(yaw_cost / duration)),
        "psi_max_deg": rad2deg(max_abs_error),
        "delta_rms_deg": rad2deg(np.sqrt(rudder_cost / duration)),
        "delta_max_deg": rad2deg(max_abs_delta),
        "saturated_fraction": saturated_fraction,
        "rudder_travel_deg": rad2deg(travel),
    }
    if mean_abs_error is not None:
        mean_abs_d = np.asarray(mean_abs_d, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.asarray(mean_abs_error, dtype=float) / mean_abs_d
        out["ndo_error_fraction"] = np.where(mean_abs_d > 0, ratio, np.nan)
    if np.ndim(yaw_cost) == 0:
        out = {k: float(v) for k, v in out.items()}
    return out


def compute_metrics(t, signals: dict, max_angle: float, step_change: float | None = None) -> dict:
    """Metrics of one run from its labelled signals.

    Parameters
    ----------
    t : ndarray, shape (n_t,)
        Times, s.
    signals : dict
        At least ``heading_error`` (rad), ``delta`` (rad); optionally ``d`` and
        ``d_hat`` (N m), ``psi`` (rad).
    max_angle : float
        Rudder limit, rad.
    step_change : float, optional
        Size of a heading change started at ``t[0]``, rad, for the step metrics.

    Returns
    -------
    dict of str to float
    """
    e = np.asarray(signals["heading_error"])
    delta = np.asarray(signals["delta"])
    ndo = {}
    if "d" in signals and "d_hat" in signals:
        d, d_hat = np.asarray(signals["d"]), np.asarray(signals["d_hat"])
        ndo = {"mean_abs_error": float(np.mean(np.abs(d - d_hat))),
               "mean_abs_d": float(np.mean(np.abs(d)))}
    out = metrics_from_sums(
        yaw_cost=_trapezoid(e**2, t),
        rudder_cost=_trapezoid(delta**2, t),
        duration=float(t[-1] - t[0]),
        max_abs_error=float(np.max(np.abs(e))),
        max_abs_delta=float(np.max(np.abs(delta))),
        saturated_fraction=float(np.mean(np.abs(delta) >= max_angle * (1.0 - SAT_TOLERANCE))),
        travel=float(np.sum(np.abs(np.diff(delta)))),
        **ndo,
    )
    if step_change is not None:
        psi = np.asarray(signals["psi"])
        out.update(step_response_metrics(t, psi, float(psi[0]), float(psi[0]) + step_change))
    return out
