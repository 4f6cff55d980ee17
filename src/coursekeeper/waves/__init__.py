"""The sea: spectra, realisations, and the wave loads (strip theory, VERES RAO, BEM).

The BEM module imports capytaine only to solve a new table; reading one needs nothing extra.
"""

from coursekeeper.waves.bem import bem_wave_load, load_bem_table
from coursekeeper.waves.rao import ForceRAO, default_force_rao, rao_wave_load, rao_wave_loads
from coursekeeper.waves.sea import WaveComponents, elevation, encounter_frequency, realise
from coursekeeper.waves.spectra import SeaState, ittc, jonswap, pierson_moskowitz
from coursekeeper.waves.strip import strip_wave_load
from coursekeeper.waves.wave_load import WaveLoad

__all__ = [
    "ForceRAO", "SeaState", "WaveComponents", "WaveLoad", "bem_wave_load", "default_force_rao",
    "elevation", "encounter_frequency", "ittc", "jonswap", "load_bem_table", "pierson_moskowitz",
    "rao_wave_load", "rao_wave_loads", "realise", "strip_wave_load",
]
