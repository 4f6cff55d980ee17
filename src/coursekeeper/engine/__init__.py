"""Simulation engines: the closed-loop kernels, the batch engine, single runs, the held-rudder
stepper, the truth-model loop, metrics and labelled results.
"""
