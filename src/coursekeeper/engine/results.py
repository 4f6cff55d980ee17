"""Attribute access to named signals, shared by the single-run and batch results."""

from __future__ import annotations


class SignalAttributes:
    """Mixin: ``result.psi`` is ``result.signals["psi"]`` for every stored signal."""

    def __getattr__(self, name):
        signals = self.__dict__.get("signals", {})
        if name in signals:
            return signals[name]
        raise AttributeError(name)

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(self.__dict__.get("signals", {})))
