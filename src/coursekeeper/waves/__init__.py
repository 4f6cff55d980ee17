"""The sea: spectra, realisations, and the wave loads (strip theory, VERES RAO, BEM).

The BEM module imports capytaine only to solve a new table; reading one needs nothing extra.
"""

from coursekeeper.numerics.lazy import lazy_exports  # noqa: E402

__all__ = [
    "ForceRAO", "SeaState", "WaveComponents", "WaveLoad", "bem_wave_load", "default_force_rao",
    "elevation", "encounter_frequency", "ittc", "jonswap", "load_bem_table", "pierson_moskowitz",
    "rao_wave_load", "rao_wave_loads", "realise", "strip_wave_load",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "bem_wave_load": "coursekeeper.waves.bem",
    "load_bem_table": "coursekeeper.waves.bem",
    "ForceRAO": "coursekeeper.waves.rao",
    "default_force_rao": "coursekeeper.waves.rao_file",
    "rao_wave_load": "coursekeeper.waves.rao_loads",
    "rao_wave_loads": "coursekeeper.waves.rao_loads",
    "WaveComponents": "coursekeeper.waves.sea",
    "elevation": "coursekeeper.waves.sea",
    "encounter_frequency": "coursekeeper.waves.sea",
    "realise": "coursekeeper.waves.sea",
    "SeaState": "coursekeeper.waves.spectra",
    "ittc": "coursekeeper.waves.spectra",
    "jonswap": "coursekeeper.waves.spectra",
    "pierson_moskowitz": "coursekeeper.waves.spectra",
    "strip_wave_load": "coursekeeper.waves.strip",
    "WaveLoad": "coursekeeper.waves.wave_load",
})
