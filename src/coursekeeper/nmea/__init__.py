"""The real-time autopilot on NMEA 0183: sentences in, rudder orders out, over UDP.

Nothing is re-exported: both modules need the optional ``pynmea2`` (``pip install
coursekeeper[nmea]``); import ``coursekeeper.nmea.autopilot`` or ``coursekeeper.nmea.realtime``.
"""

__all__ = []
