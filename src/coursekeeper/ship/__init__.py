"""The ship: vessel data, rudders and their machinery, the steering model (eq 9), hull
sections, the 4-DOF truth model.
"""
