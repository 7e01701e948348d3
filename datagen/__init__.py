"""Replica generation for single-hydrophone deep-learning source localization (Niu et al. 2019).

Units inside: m, m/s, Hz, g/cm3, dB/wavelength. km and dB appear only at the edges (CLI, plots).
"""
__version__ = "0.4.0"
