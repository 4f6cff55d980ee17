"""The autopilots known by name: one table for the configuration, the command line,
the engines, plots and reports.

Each :class:`ControllerSpec` names an autopilot class and the settings a
configuration may give it; everything else is read from the class itself, so that it
has one source: the default of each setting (the class's keyword default, see
:func:`defaults`), the integer kernel kind of the batch engine
(:attr:`~coursekeeper.autopilots.base.Autopilot.kernel_kind`) and the signals its
runs log (:attr:`~coursekeeper.autopilots.base.Autopilot.signal_names`).

A new controller goes here: write its class (a subclass of
:class:`~coursekeeper.autopilots.base.Autopilot`, with kernels if it should run in
the batch engine), add a :class:`ControllerSpec` to :data:`CONTROLLERS`, and give its
settings' valid ranges in :data:`coursekeeper.apps.config.SCHEMA`.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

from coursekeeper.autopilots.base import Autopilot
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot, NonlinearDisturbanceObserver
from coursekeeper.autopilots.pid import PIDAutopilot
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot, SlidingModeAutopilot
from coursekeeper.validation import InputError

__all__ = ["ControllerSpec", "CONTROLLERS", "NAMES", "OBSERVERS", "defaults", "make", "spec",
           "kind_labels", "signal_names"]


@dataclass(frozen=True)
class ControllerSpec:
    """One autopilot known by name.

    Parameters
    ----------
    name : str
        Its name in configurations, campaigns and on the command line.
    label : str
        Its name in figures and tables.
    colour : str
        Its matplotlib colour in figures.
    cls : type
        The :class:`~coursekeeper.autopilots.base.Autopilot` subclass.
    settings : tuple of str
        Keyword arguments of the class that a configuration may set.
    in_paper : bool
        True for the paper's three laws, False for the baseline.
    builder : str
        ``"__init__"`` to build with ``cls(design, **settings)``, or the name of a
        classmethod ``cls.builder(design, **settings)`` (a tuning rule) whose keyword
        defaults are the settings' defaults.
    """

    name: str
    label: str
    colour: str
    cls: type
    settings: tuple
    in_paper: bool = True
    builder: str = "__init__"

    @property
    def kind(self) -> int:
        """Kernel kind of the batch engine."""
        return self.cls.kernel_kind

    @property
    def signals(self) -> tuple:
        """Signals its runs log besides heading, rate, rudder and disturbance."""
        return self.cls.signal_names


CONTROLLERS = {spec.name: spec for spec in (
    ControllerSpec("smc", "SMC", "tab:blue", SlidingModeAutopilot,
                   ("eta", "k", "phi", "switching", "gain_units")),
    ControllerSpec("asmc", "ASMC", "tab:orange", AdaptiveSlidingModeAutopilot,
                   ("eta0", "alpha", "eta_min", "eta_max", "dead_zone", "k", "phi",
                    "switching", "gain_units")),
    ControllerSpec("asmc_ndo", "ASMC+NDO", "tab:green", AsmcNdoAutopilot,
                   ("eta0", "alpha", "eta_min", "eta_max", "dead_zone", "a", "c", "k", "phi",
                    "switching", "gain_units")),
    ControllerSpec("pid", "PID (baseline)", "tab:gray", PIDAutopilot,
                   ("bandwidth", "damping", "integral_ratio"), in_paper=False,
                   builder="tuned"),
)}
"""The autopilots of the configuration, in the order of the paper's tables."""

NAMES = tuple(CONTROLLERS)
"""Their names: ``("smc", "asmc", "asmc_ndo", "pid")``."""

OBSERVERS = (NonlinearDisturbanceObserver,)
"""Kernel kinds that are not autopilots (the standalone observer of eqs 32-42)."""


def spec(name: str) -> ControllerSpec:
    """The :class:`ControllerSpec` of ``name``; an unknown name is an :class:`InputError`.

    Parameters
    ----------
    name : str
        A controller name of :data:`NAMES`.
    """
    if name not in CONTROLLERS:
        raise InputError(f"controller must be one of {list(NAMES)}, got {name!r}")
    return CONTROLLERS[name]


def _keyword_defaults(function) -> dict:
    return {p.name: p.default for p in inspect.signature(function).parameters.values()
            if p.default is not inspect.Parameter.empty}


def defaults(name: str) -> dict:
    """Default of every configurable setting of ``name``, read from its class.

    The keyword defaults of the class's ``__init__`` along its base classes (a
    subclass's own default wins), or of its builder classmethod.

    Parameters
    ----------
    name : str
        A controller name of :data:`NAMES`.

    Returns
    -------
    dict of str to object
        ``{setting: default}`` for :attr:`ControllerSpec.settings`, in the units the
        class takes (``gain_units`` for the sliding-mode gains).
    """
    s = spec(name)
    found = {}
    if s.builder == "__init__":
        for cls in reversed(s.cls.__mro__):
            if "__init__" in vars(cls) and issubclass(cls, Autopilot):
                found.update(_keyword_defaults(vars(cls)["__init__"]))
    else:
        found = _keyword_defaults(getattr(s.cls, s.builder))
    missing = [k for k in s.settings if k not in found]
    if missing:
        raise RuntimeError(f"{s.cls.__name__} has no default for {missing}")
    return {k: found[k] for k in s.settings}


def make(name: str, design, **settings) -> Autopilot:
    """Build the autopilot ``name`` on ``design`` with ``settings`` (the rest default).

    Parameters
    ----------
    name : str
        A controller name of :data:`NAMES`.
    design : SteeringModel
        The design model (eq 9) of the sliding-mode laws and the PID tuning.
    **settings
        Any of :attr:`ControllerSpec.settings`; for ``pid`` also ``kp``, ``ki`` and
        ``kd`` together, which replace the tuning rule.

    Returns
    -------
    Autopilot
    """
    s = spec(name)
    gains = [settings.get(k) is not None for k in ("kp", "ki", "kd")]
    if name == "pid" and any(gains):
        if not all(gains):
            raise InputError("pid gains kp, ki and kd must be given together (or none, to tune)")
        return PIDAutopilot(kp=settings["kp"], ki=settings["ki"], kd=settings["kd"],
                            design=design)
    unknown = sorted(set(settings) - set(s.settings) - ({"kp", "ki", "kd"} if name == "pid"
                                                        else set()))
    if unknown:
        raise InputError(f"{name} has no setting {unknown[0]!r} (settings: {list(s.settings)})")
    kw = {k: v for k, v in settings.items() if k in s.settings}
    if s.builder == "__init__":
        return s.cls(design, **kw)
    return getattr(s.cls, s.builder)(design, **kw)


def kind_labels() -> dict:
    """Label of every kernel kind (autopilots and observers), by kind: ``{1: "SMC", ...}``."""
    labels = {c.kind: c.label for c in CONTROLLERS.values()}
    labels.update({c.kernel_kind: c.__name__ for c in OBSERVERS})
    return labels


def signal_names() -> dict:
    """Logged signals of every kernel kind (autopilots and observers), by kind."""
    classes = [c.cls for c in CONTROLLERS.values()] + list(OBSERVERS)
    return {c.kernel_kind: tuple(c.signal_names) for c in classes}
