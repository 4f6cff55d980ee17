"""The real-time autopilot on NMEA 0183: sentences in, rudder orders out, over UDP."""
