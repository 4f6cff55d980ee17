"""The sea: spectra, realisations, and the wave loads (strip theory, VERES RAO, BEM)."""
