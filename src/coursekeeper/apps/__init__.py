"""Applications: configuration, command line, the paper's reproduction and report, plots,
campaigns, manoeuvres, benchmarks, output folders.

Nothing is re-exported: the applications pull in matplotlib, TOML writers and the
command line; import the module you need (``coursekeeper.apps.config`` ...).
"""

__all__ = []
