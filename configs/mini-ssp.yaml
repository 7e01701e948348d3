# The mini grid with a sound-speed profile per environment (datagen.problem.profiles): the same
# 2,904 seabeds as mini.yaml, each under a water column of its own drawn from the `thermocline`
# family, so that the networks learn across profiles instead of the paper's one isovelocity column
# (its first limitation, Sec. V). The prior spans summer columns (a warm mixed layer over a
# thermocline, up to 50 m/s faster at the surface: the mismatch suite's ssp-summer factor draws
# 20-50 m/s) through isovelocity to winter's upward-refracting ones (up to 20 m/s slower at the
# surface). The bottom speed stops at 1495 m/s so that the fastest surface, 1545 m/s, stays below
# the slowest sediment's 1550 m/s (a mode must be trapped). Validation and test environments keep
# the base file's isovelocity column, so the paper's suite is asked unchanged.
base: mini.yaml

grid:
  water:
    depth:       [68.0, 73.0, 11]         # m, every 0.5 m (Table 2)
    ssp:
      family: thermocline
      seed: 19
      surface_delta_m_s: [-20.0, 50.0]    # surface minus bottom speed, m/s
      mixed_layer_m:     [0.0, 30.0]      # m
      thermocline_m:     [5.0, 80.0]      # m
      bottom_m_s:        [1470.0, 1495.0] # m/s
  sediment:
    thickness:   [2.0, 30.0, 8]           # m, every 4 m (Table 2)
    speed:       [1550.0, 1650.0, 11]     # m/s, every 10 m/s (Table 2)
    density:     [1.65, 1.65, 1]          # g/cm3, one Table 2 value
    attenuation: [0.04, 0.04, 1]          # dB/wavelength, one Table 2 value
  basement:
    speed:       [1650.0, 1890.0, 3]      # m/s, every 120 m/s (30)
    density:     [1.8, 1.8, 1]            # g/cm3
    attenuation: [0.05, 0.05, 1]          # dB/wavelength
