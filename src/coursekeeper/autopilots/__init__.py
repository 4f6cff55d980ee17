"""The autopilots: the base class, the sliding surface, SMC, ASMC, ASMC+NDO and PID."""
