"""Autopilot settings matched to a real steering gear (rate limit and lag).

The paper's laws assume an ideal rudder. On a gear that turns the rudder at a few
degrees per second they fall into a limit cycle: inside the boundary layer the
sliding-mode law is linear with bandwidth ``lambda = eta / phi`` (1/s; the paper's 2 for
SMC, up to ``eta_max / phi = 10`` for the adaptive laws), and the NDO feeds the estimated
first-order wave moment straight back into the rudder (eq 46). Both ask for rudder rates
the gear does not have (about 240 deg/s for ASMC+NDO in the paper's sea); the rate limit
then adds a large, amplitude-dependent phase lag and the loop oscillates hard over to
hard over.

The remedy here is the classic one of sliding-mode design with unmodelled actuator
dynamics, Slotine's *balance condition* (Slotine & Li, *Applied Nonlinear Control*, 1991,
sec. 7.2): the bandwidth inside the boundary layer must stay below what the actuator can
follow. A rate-limited gear follows a rudder motion of amplitude ``A`` at frequency ``w``
only while ``A w <= R``. Inside the boundary layer the rudder demand is, from eq 24 with
``s = h1 r + h2 e``,

    delta ~ -((k + lambda) r + lambda h2 e) / a3,

and in waves it is the yaw-rate term that moves fast: its rate is about
``w_e (k + lambda) r_w / |a3|`` with ``r_w`` the first-order yaw rate RMS. For the naval
vessel in the paper's sea (``w_e`` about 1.1 rad/s, ``r_w`` about 0.7 deg/s, ``a3 = -0.077``)
that is ``10 (k + lambda)`` deg/s RMS. Keeping its RMS at a third of the gear's rate ``R``
(so that peaks of three standard deviations are still followed) bounds the *total* yaw-rate
gain of the law:

    k + lambda <= Lambda_gear = R / GEAR_RATE_PER_BANDWIDTH,   30 deg/s per 1/s,

and a lag ``T`` bounds it too, ``Lambda_gear <= 1 / (GEAR_LAG_MARGIN T)`` (the loop's
corner a twelfth of the gear's own: a lag's phase at the wave frequency, 29 deg for
``T = 0.5 s``, is what the laws cannot follow; measured, a sixth left them 2-4 % behind
PID on a 0.5 s lag).

*Sharing the budget between k and the boundary layer.* Inside the layer the loop is
``s' = -lambda s`` on ``s = h1 r + h2 e`` with ``h2 = (k - a1) h1`` (eq 18), so the
heading error obeys

    e'' + (lambda + h2 / h1) e' + lambda (h2 / h1) e = 0,

two poles, ``-lambda`` and ``-(k - a1)``, whose sum ``Lambda_gear - a1`` the budget fixes
(the layer gets what ``k`` leaves, ``lambda = lambda_gear = Lambda_gear - k``). Their
product, the loop's heading stiffness, sets how well a slowly varying yaw moment is
resisted (a law without integral action has nothing else against it); it is largest when
the two poles meet (critical damping, ``k = (Lambda_gear + a1) / 2``, negative on a slow
gear: the law then takes back part of the hull's own yaw damping, ``k - a1`` staying
positive). Each split is a damping ratio ``zeta`` of the heading
loop; the rule takes ``zeta = GEAR_HEADING_DAMPING`` with the slower pole on ``lambda``:

    k_gear = a1 + (Lambda_gear - a1) (1 + sqrt(1 - 1 / zeta^2)) / 2.                  (3)

The budget counts the yaw-rate term only; the stiffer split makes the heading term
``lambda (h2 / h1) e`` count too: at ``w_e`` its rudder rate is ``lambda h2 / ((k + lambda)
h1 w_e)`` of the yaw-rate term's (0.37 on the SOLAS gear, 0.16 with the first split), in
quadrature with it, so the rate RMS is about 7 % above the budget's, inside its factor-3
margin (no limit cycle, tested on every gear). A larger ``zeta`` gives up stiffness for
less heading gain at the wave frequency; the value
is the measured trade between the two plants (``docs/steering_gear.md``: on the eq 9 ship
the stiffness buys nothing, on the surge-sway-roll-yaw truth model the slowly varying yaw
moments are half the heading error). The earlier rule (``k = Lambda_gear / 2``, ``zeta``
1.7 on the SOLAS gear) left the 4-DOF ship 14 % behind PID there. Then:

* every sliding-mode law: ``k <= k_gear`` (the paper's 0.1 is kept where ``k_gear`` is
  larger, on gears of about 8 deg/s and more);
* SMC: ``phi >= eta / lambda_gear``;
* ASMC and ASMC+NDO: ``phi >= eta_max / lambda_gear`` (the bandwidth stays at or below
  ``lambda_gear`` wherever the adaptive gain goes inside its projection bounds);
* ASMC+NDO: the observer stays fast (its gain ``a`` is kept) and eq 46 cancels only the
  share ``c`` of its estimate that the gear can follow (below); behind a wave filter the
  observer sees no first-order wave motion and the whole estimate is cancelled;
* the ideal switching ``sgn(s)`` has no boundary layer to widen: it is refused on a real
  gear (its chattering is a limit cycle by construction);
* PID (the tuning rule of :meth:`~coursekeeper.autopilots.pid.PIDAutopilot.tuned`, 0.2 rad/s)
  is left as it is: it already leaves the first-order waves alone (0.9 deg of rudder RMS
  in the paper's sea) and needs no change on any gear of 2.3 deg/s or more (tested).

The 30 deg/s come from the paper's sea at Hs 4 m; a rougher sea asks more of the gear
(the yaw-rate RMS grows with Hs), which the measured table of ``docs/steering_gear.md``
shows up to Hs 6 m.

*The observer on a rate-limited gear: partial cancellation with the phase kept.*
Eq 46 cancels the estimated disturbance, ``delta_ff = -(a4 / a3) d_hat``, and the observer of
eqs 41-42 fed the applied rudder estimates, for a model that matches, ``d_hat = a / (s + a) d``
(eq 37: the error decays as ``exp(-a t)``). Cancelling the whole first-order wave moment of the
paper's sea takes some 15 deg of rudder RMS at ``w_e ~ 1.1`` rad/s and, with the spectrum's
tail, about 26 deg/s of rudder rate RMS at Hs 4 m: no real gear follows it. What the gear
*can* follow is a linear share of it, ``c delta_ff``. With the observer fast (``a >> w_e``:
its estimate lags the moment by ``atan(w_e / a)``, 2 deg at the paper's 30 1/s) the
share is in phase with the moment, and the yaw moment left to the ship is

    a4 d - c a4 d_hat  ~  (1 - c) a4 d,

so that the first-order heading response falls by the factor ``1 - c`` below ASMC's, whose
feedback is the same. Two ways of fitting the same rudder to the gear do not work, and are
not used: slowing the observer (the old ``a <= lambda_gear / 16`` of this module) leaves an
estimate that lags the waves by nearly 90 deg, and letting the gear's rate limit clip the
whole cancellation lags it too; a cancellation that lags by ``phi`` leaves
``|1 - c exp(-j phi)|``, which exceeds 1 (it adds to the wave) once ``cos phi < c / 2``.
Linear scaling keeps the phase.

Per unit of rudder rate this is the efficient use of the gear in waves: the in-phase share
lowers the heading response linearly in ``c``, while more yaw-rate feedback ``K`` (in
quadrature with the moment at ``w_e``) lowers it only as ``1 - K^2 / (2 w_e^2)``. The share
is bounded as the feedback's rate is (peaks of three standard deviations followed): its own
rate RMS at most a third of the gear's rate,

    c = min(1, R / (FEEDFORWARD_RATE_MARGIN rho)),                                (1)

    rho = |a4 / a3| sqrt( sum_i (1/2) |D_i|^2 w_i^2 a^2 / (w_i^2 + a^2) ),           (2)

``rho`` being the rudder rate RMS of the whole cancellation (eq 46 through the observer's
``a / (s + a)``) in the sea the law is designed for, from its moment components ``D_i`` at
encounter frequencies ``w_i`` (eq 14; :func:`cancellation_rate`). ``R / 3`` is the same
margin as the feedback's; on the VERES table it puts ``c`` a little below the share that
measured best in every cell of the table of ``docs/steering_gear.md`` (a scan of ``c``: the
best share is 1.3 to 3 times (1), and twice the best share is worse than ASMC, the
gear then clipping the cancellation and lagging it). ``c`` is fixed by design from the gear
and the design sea (the sea the configuration describes, as a ship's autopilot has its
weather setting); without one, :data:`DEFAULT_CANCELLATION_RATE` (the paper's sea at Hs 4 m)
is assumed. A sea rougher than designed for asks more of the gear than (1) allows; measured
(ASMC+NDO against ASMC, seeds 1-3, VERES table, gears 2.32 to 20 deg/s): a design for Hs 4 m
in Hs 6 m is 2.2 to 4.6 % below ASMC, a design for Hs 2 m in Hs 4 m 4.2 to 7.3 % below, but
in Hs 6 m 20 % above on the 20 deg/s gear (6 % above on 10 deg/s); a design for Hs 6 m in
Hs 2 m stays below (1.6 to 15 %). Design for the roughest sea expected. The feedback part
is the same as ASMC's and keeps the balance condition ``k + lambda <= Lambda_gear``; the
observer is fed the applied rudder (eq 41 after the gear), so that a rudder lagging its
order is not mistaken for a disturbance.

The price: a steady moment (wind, current, wave drift) is cancelled by the same share ``c``
only, the rest left to the wide boundary layer (a standing heading error ``(1 - c)`` times
ASMC's). One observer state cannot both cancel the waves in phase (a fast pole) and
integrate a steady moment fully (a slow one); behind the wave filter it does the latter.

Each rule only ever *widens* the boundary layer, *lowers* ``k`` or ``c``: settings already
gentler than the gear needs are kept. What this buys and costs is measured in
``docs/steering_gear.md``.
"""

from __future__ import annotations

import math

import numpy as np

from coursekeeper.autopilots import registry
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.validation import InputError, non_negative, positive

GEAR_RATE_PER_BANDWIDTH = float(np.deg2rad(30.0))
"""Gear rate needed per unit of the law's total yaw-rate gain ``k + lambda``, rad/s per 1/s
(module docstring)."""

GEAR_LAG_MARGIN = 12.0
"""The total gain stays at least this factor below the gear's own corner ``1 / T``."""

GEAR_HEADING_DAMPING = 1.1
"""Damping ratio of the heading loop inside the boundary layer that sets how the gear's
budget is shared between ``k`` and the layer (eq 3 of the module docstring)."""

FEEDFORWARD_RATE_MARGIN = 3.0
"""The cancellation's rudder-rate RMS stays this factor below the gear's rate (eq 1 of the
module docstring)."""

DEFAULT_CANCELLATION_RATE = float(np.deg2rad(26.2))
"""Rudder-rate RMS of the whole cancellation assumed when no design sea is given, or a calm
one, rad/s: the paper's sea at Hs 4 m (ITTC T1 8 s, 135 deg, 15 kn, VERES table about the
CG, the default; the observer's ``a = 30`` 1/s; :func:`cancellation_rate`; 29.2 deg/s
with the table as tabulated)."""

_SWITCHING_GAIN = {"smc": "eta", "asmc": "eta_max", "asmc_ndo": "eta_max"}
"""The setting that bounds each sliding-mode law's switching gain from above."""


def gear_bandwidth(actuator: RudderActuator) -> float:
    """The largest total yaw-rate gain ``k + lambda`` the gear supports, 1/s.

    Parameters
    ----------
    actuator : RudderActuator
        The steering gear: rate limit ``max_rate`` (rad/s) and time constant (s).

    Returns
    -------
    float
        ``Lambda_gear = min(max_rate / GEAR_RATE_PER_BANDWIDTH, 1 / (12 T))``; ``inf`` for
        an ideal rudder (no rate limit, no lag).
    """
    if not isinstance(actuator, RudderActuator):
        raise InputError(f"actuator must be a RudderActuator, got {actuator!r}")
    bound = math.inf
    if actuator.max_rate is not None:
        bound = actuator.max_rate / GEAR_RATE_PER_BANDWIDTH
    if actuator.time_constant is not None:
        bound = min(bound, 1.0 / (GEAR_LAG_MARGIN * actuator.time_constant))
    return bound


def cancellation_rate(design, load, a: float) -> float:
    """Rudder-rate RMS of eq 46's whole cancellation in a sea, rad/s (eq 2 of the module).

    Parameters
    ----------
    design : SteeringModel
        The law's design model (eq 9; its ``a3``, 1/s^2, and ``a4``, 1/(kg m^2)).
    load : WaveLoad
        The design sea's yaw moment components (eq 14): amplitudes ``D_i``, N m, at
        encounter frequencies ``w_i``, rad/s.
    a : float
        Observer gain, 1/s (eq 38): the estimate is the moment through ``a / (s + a)``.

    Returns
    -------
    float
        ``|a4 / a3| sqrt(sum_i D_i^2 w_i^2 a^2 / (2 (w_i^2 + a^2)))``, rad/s.
    """
    from coursekeeper.ship.steering import SteeringModel

    if not isinstance(design, SteeringModel):
        raise InputError(f"design must be a SteeringModel, got {design!r}")
    # read by its fields: waves/ is a sibling layer that autopilots/ may not import
    omega, amplitude = getattr(load, "omega_e", None), getattr(load, "amplitude", None)
    if omega is None or amplitude is None:
        raise InputError(f"load must be a WaveLoad (omega_e and amplitude), got {load!r}")
    a = positive("a", a)
    w2 = np.asarray(omega, dtype=float) ** 2
    var = 0.5 * np.asarray(amplitude, dtype=float) ** 2 * w2 * a * a / (w2 + a * a)  # eq 2
    return float(abs(design.a4 / design.a3) * math.sqrt(float(np.sum(var))))


def feedforward_share(actuator: RudderActuator, rate: float) -> float:
    """Share ``c`` of eq 46's cancellation that the gear follows in phase (module eq 1).

    Parameters
    ----------
    actuator : RudderActuator
        The steering gear (its rate limit ``max_rate``, rad/s).
    rate : float
        Rudder-rate RMS of the whole cancellation in the design sea, rad/s
        (:func:`cancellation_rate`).

    Returns
    -------
    float
        ``min(1, max_rate / (3 rate))``; 1 for a gear without a rate limit.
    """
    if not isinstance(actuator, RudderActuator):
        raise InputError(f"actuator must be a RudderActuator, got {actuator!r}")
    rate = non_negative("rate", rate)
    if actuator.max_rate is None or rate == 0.0:
        return 1.0
    return float(min(1.0, actuator.max_rate / (FEEDFORWARD_RATE_MARGIN * rate)))


def rate_feedback_gain(design, budget: float) -> float:
    """The yaw-rate feedback ``k_gear`` a gear's budget leaves a sliding-mode law, 1/s.

    Parameters
    ----------
    design : SteeringModel
        The law's design model (eq 9; its ``a1``, 1/s).
    budget : float
        The gear's budget ``Lambda_gear`` for the total yaw-rate gain, 1/s
        (:func:`gear_bandwidth`).

    Returns
    -------
    float
        ``a1 + (Lambda_gear - a1) (1 + sqrt(1 - 1 / zeta^2)) / 2`` with ``zeta =``
        :data:`GEAR_HEADING_DAMPING` (module eq 3): the heading loop's poles
        ``-(k - a1)`` and ``-(Lambda_gear - k)`` at damping ratio ``zeta``.

    Raises
    ------
    InputError
        A budget at or below ``a1`` (an unstable ship, ``a1 > 0``, on a gear too slow to
        hold it).
    """
    from coursekeeper.ship.steering import SteeringModel

    if not isinstance(design, SteeringModel):
        raise InputError(f"design must be a SteeringModel, got {design!r}")
    budget = positive("budget", budget)
    if budget <= design.a1:
        raise InputError(f"the steering gear is too slow for this ship (actuator.max_rate and "
                         f"time_constant): its budget {budget!r} 1/s must exceed the ship's "
                         f"a1 = {design.a1!r} 1/s")
    zeta = GEAR_HEADING_DAMPING
    return float(design.a1 + 0.5 * (budget - design.a1) * (1.0 + math.sqrt(1.0 - zeta**-2)))


def gear_matched_settings(name: str, settings: dict, actuator: RudderActuator, *, design,
                          wave_filtered: bool = False, load=None) -> dict:
    """Settings of autopilot ``name`` with the boundary layer and observer fit for the gear.

    Parameters
    ----------
    name : str
        A controller name (``"smc"``, ``"asmc"``, ``"asmc_ndo"``, ``"pid"``).
    settings : dict
        Its settings as :func:`coursekeeper.autopilots.registry.make` takes them (``eta``,
        ``eta_max`` and ``phi`` in the law's ``gain_units``; ``a`` in 1/s); missing ones
        take the class defaults.
    actuator : RudderActuator
        The steering gear.
    design : SteeringModel
        The law's design model (eq 9): its ``a1`` shares the gear's budget (module eq 3),
        with ``load`` it gives the share ``c`` of ASMC+NDO.
    wave_filtered : bool
        True when the law steers on a wave filter's estimate
        (:class:`~coursekeeper.autopilots.wave_filtered_autopilot.WaveFilteredAutopilot`): the
        observer's input then holds no first-order wave motion, and the whole estimate is
        cancelled.
    load : WaveLoad, optional
        The design sea's yaw moment (eq 14); without it the cancellation is assumed to
        need :data:`DEFAULT_CANCELLATION_RATE`.

    Returns
    -------
    dict
        A new dict: ``settings`` with ``k`` lowered to :func:`rate_feedback_gain`, ``phi`` widened
        to ``eta / lambda_gear`` (SMC) or ``eta_max / lambda_gear`` (ASMC, ASMC+NDO), with
        ``lambda_gear = Lambda_gear - k``, and, without a wave filter, the share ``c`` of
        eq 46 lowered to :func:`feedforward_share` (ASMC+NDO; the observer gain ``a`` is
        kept), each only where beyond what the gear follows (module docstring); unchanged
        for an ideal rudder and for PID.

    Raises
    ------
    InputError
        ``switching = "sign"`` on a real gear (no boundary layer to fit), or a gear too
        slow for any gain (``Lambda_gear`` below 1e-6 1/s).
    """
    out = dict(settings)
    budget = gear_bandwidth(actuator)
    if name not in _SWITCHING_GAIN or math.isinf(budget):
        return out
    if budget < 1e-6:
        raise InputError(f"actuator.max_rate is too slow to steer with, got "
                         f"{actuator.max_rate!r} rad/s (time constant "
                         f"{actuator.time_constant!r} s)")
    defaults = registry.defaults(name)

    def get(key):
        value = out.get(key)
        return defaults[key] if value is None else value

    if get("switching") == "sign":
        raise InputError(f"{name}.switching 'sign' cannot be fitted to a real steering gear "
                         "(no boundary layer); use 'tanh' or actuator.match_autopilots = false")
    k = float(min(get("k"), rate_feedback_gain(design, budget)))  # module eq 3
    if k != get("k"):
        out["k"] = k
    bandwidth = budget - k  # what is left of the gear's budget for the boundary layer
    out["phi"] = float(max(get("phi"), get(_SWITCHING_GAIN[name]) / bandwidth))  # balance
    if name == "asmc_ndo" and not wave_filtered:
        rate = (DEFAULT_CANCELLATION_RATE if load is None
                else cancellation_rate(design, load, get("a")))
        if rate <= 0.0:  # a calm design sea says nothing of the sea it will meet: c = 1
            rate = DEFAULT_CANCELLATION_RATE  # there would be the worst setting in waves
        share = float(min(get("c"), feedforward_share(actuator, rate)))  # module eq 1
        if share != get("c"):
            out["c"] = share
    return out


__all__ = ["DEFAULT_CANCELLATION_RATE", "FEEDFORWARD_RATE_MARGIN", "GEAR_HEADING_DAMPING",
           "GEAR_LAG_MARGIN", "GEAR_RATE_PER_BANDWIDTH", "cancellation_rate",
           "feedforward_share", "gear_bandwidth", "gear_matched_settings",
           "rate_feedback_gain"]
