"""Applications: configuration, command line, the paper's reproduction and report, plots,
campaigns, manoeuvres, benchmarks, output folders.
"""
