"""Identification of the steering model of eq 9 from recorded heading, rate and rudder.

The model fitted is eq 9 with a constant in place of the wave moment::

    r' = a1 r + a2 r|r| + a3 delta + b,        psi' = r

where ``b`` (rad/s^2) takes the mean wave yaw moment and any rudder offset (a rudder
angle ``-b/a3`` holds the course); ``a4 d`` itself cannot be identified without a measured
moment. Two estimators, both with confidence intervals, each in its own module:

* :func:`~coursekeeper.ship.equation_error.equation_error_fit`, linear least squares on the
  model with filtered derivatives (:mod:`coursekeeper.ship.equation_error`);
* :func:`~coursekeeper.ship.output_error.output_error_fit`, which simulates eq 9 with the
  recorded rudder from a fitted initial state and fits the coefficients to the heading and
  rate (:mod:`coursekeeper.ship.output_error`).

Both take a record on a uniform grid
(:func:`~coursekeeper.ship.identification_record.uniform_record`) and return an
:class:`~coursekeeper.ship.identified_model.IdentifiedModel`.
The residuals of both are correlated in time (filtered noise, wave moments, model error),
so both use the sandwich (HAC, Newey-West) covariance of
:mod:`coursekeeper.ship.identification_record`. The intervals are normal at the given
level; Nomoto's ``K = -a3/a1`` and ``T = -1/a1`` get theirs by the delta method.

This module judges whether a record determines eq 9 at all (:func:`identifiability`: a
course-keeping log in waves does not) and chains the steps (:func:`identify`: checked,
put on a uniform grid, fitted, judged).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coursekeeper.ship.equation_error import equation_error_fit
from coursekeeper.ship.identification_record import uniform_record
from coursekeeper.ship.identified_model import IdentifiedModel
from coursekeeper.ship.output_error import output_error_fit, simulate_response
from coursekeeper.validation import InputError


@dataclass(frozen=True)
class Identifiability:
    """Whether a record determines eq 9, judged from its two fits.

    Parameters
    ----------
    refusals : tuple of str
        Reasons the fitted model is not a model of the ship (empty: usable).
    warnings : tuple of str
        Reasons to use it with care.
    explained : float
        Share of the rate of turn's variance that the rudder explains through the fitted
        model (the output error's simulated rate against the recorded one), dimensionless
        (1: all of it; near 0: the disturbance dominates).
    """

    refusals: tuple
    warnings: tuple
    explained: float

    @property
    def usable(self) -> bool:
        """No refusal."""
        return not self.refusals


MIN_EXPLAINED = 0.5
"""Least share of the rate's variance the rudder must explain (zig-zags 0.997 and more;
the paper's course keeping in Hs 4 m: 0.01 under ASMC+NDO)."""


WARN_EXPLAINED = 0.9
"""Below this share, the model is kept with a warning."""


def identifiability(t, psi, r, delta, ee: IdentifiedModel, oe: IdentifiedModel,
                    method: str = "output_error") -> Identifiability:
    """Judge whether a record determines eq 9: excitation, signs, intervals, agreement.

    A course-keeping log in waves does not: the feedback makes the rudder a function of
    the wave-driven heading, so the unmeasured wave moment is correlated with the rudder
    and biases every coefficient, the two estimators differently (measured on 300-600 s
    logs at Hs 4 m: PID and SMC give ``a3 > 0`` and ``T`` of 0.03 s by output error, ``a1
    > 0`` by equation error; ASMC+NDO's rudder explains 1 % of the rate). Refused:

    * the rudder explains less than :data:`MIN_EXPLAINED` of the rate of turn's variance
      through the fitted model (the output error's simulated rate);
    * ``a3 >= 0`` (a rudder to port, eq-9 sign, turns every ship to port: ``a3 < 0``), or
      its interval contains 0;
    * the two estimators disagree on the sign of ``a1`` or ``a3``, or by more than a
      factor 2 on ``a3``;
    * ``|T|`` shorter than two sample steps (a response the record cannot resolve).

    Warned: ``a1 >= 0`` (directionally unstable) or its interval containing 0 (``T`` not
    determined), and an explained share below :data:`WARN_EXPLAINED`.

    Parameters
    ----------
    t, psi, r, delta : ndarray
        The uniform record (s, rad, rad/s, rad).
    ee, oe : IdentifiedModel
        Its equation-error and output-error fits.
    method : str, optional
        The fit to be used, ``"output_error"`` or ``"equation_error"``.

    Returns
    -------
    Identifiability
    """
    fit = oe if method == "output_error" else ee
    with np.errstate(all="ignore"):
        _, rs = simulate_response(t, delta, oe.a1, oe.a2, oe.a3, oe.b,
                                  oe.extra.get("r0", float(r[0])), 0.0)
        var = float(np.var(r))
        explained = 1.0 - float(np.var(rs - r)) / var if var > 0 else 0.0
    explained = explained if math.isfinite(explained) else -math.inf
    ci = fit.intervals()
    dt = float(t[1] - t[0])
    refusals, warnings = [], []
    if explained < MIN_EXPLAINED:
        refusals.append(f"the rudder explains {max(explained, 0.0):.0%} of the rate of turn "
                        f"(needs {MIN_EXPLAINED:.0%}): the disturbance dominates")
    if fit.a3 >= 0.0:
        refusals.append(f"a3 = {fit.a3:+.3g} 1/s^2, the wrong sign (every ship's is < 0)")
    elif ci["a3"][1] >= 0.0:
        refusals.append(f"a3's {fit.level:.0%} interval [{ci['a3'][0]:.3g}, "
                        f"{ci['a3'][1]:.3g}] contains 0")
    if (math.copysign(1.0, ee.a3) != math.copysign(1.0, oe.a3)
            or math.copysign(1.0, ee.a1) != math.copysign(1.0, oe.a1)
            or not 0.5 <= ee.a3 / oe.a3 <= 2.0):
        refusals.append(f"the estimators disagree (equation / output error: a1 {ee.a1:.3g} / "
                        f"{oe.a1:.3g}, a3 {ee.a3:.3g} / {oe.a3:.3g})")
    if abs(fit.T) < 2.0 * dt:
        refusals.append(f"T = {fit.T:.3g} s is shorter than two sample steps "
                        f"({2.0 * dt:g} s)")
    if fit.a1 >= 0.0:
        warnings.append(f"a1 = {fit.a1:+.3g} 1/s >= 0: the fitted ship is directionally "
                        f"unstable")
    elif ci["a1"][1] >= 0.0:
        warnings.append(f"a1's {fit.level:.0%} interval [{ci['a1'][0]:.3g}, "
                        f"{ci['a1'][1]:.3g}] contains 0: T is not determined")
    if MIN_EXPLAINED <= explained < WARN_EXPLAINED:
        warnings.append(f"the rudder explains only {explained:.0%} of the rate of turn")
    return Identifiability(tuple(refusals), tuple(warnings), float(explained))


def identify(t, psi, r, delta, *, method: str = "output_error", smoothing: float = 1.0,
             quadratic: bool = True, level: float = 0.95,
             check: bool = True) -> IdentifiedModel:
    """Identify eq 9 from a record: checked, put on a uniform grid, fitted.

    Parameters
    ----------
    t : array_like
        Sample times, s.
    psi : array_like
        Heading, rad (unwrapped).
    r : array_like
        Rate of turn, rad/s.
    delta : array_like
        Rudder angle reached, rad (eq-9 sign).
    method : str, optional
        ``"output_error"`` (default, started from the equation error) or
        ``"equation_error"``.
    smoothing : float, optional
        Kernel of the equation-error fit, s.
    quadratic : bool, optional
        Fit ``a2`` (default); False holds it at 0.
    level : float, optional
        Confidence level, dimensionless.
    check : bool, optional
        Refuse a record that does not determine eq 9 (:func:`identifiability`; default);
        False returns the fit whatever it is worth.

    Returns
    -------
    IdentifiedModel

    Raises
    ------
    InputError
        A bad record or, with ``check``, one :func:`identifiability` refuses (the reasons
        on one line).
    """
    if method not in ("output_error", "equation_error"):
        raise InputError(f"method must be 'output_error' or 'equation_error', got {method!r}")
    t, psi, r, delta = uniform_record(t, psi, r, delta)
    ee = equation_error_fit(t, r, delta, smoothing=smoothing, quadratic=quadratic, level=level)
    if method == "equation_error" and not check:
        return ee
    oe = output_error_fit(t, psi, r, delta, quadratic=quadratic, level=level, initial=ee)
    if check:
        verdict = identifiability(t, psi, r, delta, ee, oe, method)
        if not verdict.usable:
            raise InputError(f"the record does not determine eq 9: "
                             f"{'; '.join(verdict.refusals[:2])}")
    return oe if method == "output_error" else ee


__all__ = ["MIN_EXPLAINED", "WARN_EXPLAINED", "Identifiability", "identifiability", "identify"]
