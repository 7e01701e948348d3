# Table 2's grid with a sound-speed profile per environment (datagen.problem.profiles): the paper's
# 139,392 seabeds, each under a water column of its own drawn from the `thermocline` family (the
# prior of configs/mini-ssp.yaml, which says what it spans), in place of the one isovelocity column
# the paper trains on. Validation and test environments keep the base file's column.
base: paper.yaml

grid:                                     # Table 2, training set, and a profile prior
  water:
    depth:       [68.0, 73.0, 11]         # m
    ssp:
      family: thermocline
      seed: 19
      surface_delta_m_s: [-20.0, 50.0]    # surface minus bottom speed, m/s
      mixed_layer_m:     [0.0, 30.0]      # m
      thermocline_m:     [5.0, 80.0]      # m
      bottom_m_s:        [1470.0, 1495.0] # m/s
  sediment:
    thickness:   [2.0, 30.0, 8]           # m
    speed:       [1550.0, 1650.0, 11]     # m/s
    density:     [1.55, 1.70, 4]          # g/cm3
    attenuation: [0.01, 0.10, 4]          # dB/wavelength
  basement:
    speed:       [1650.0, 1890.0, 9]      # m/s
    density:     [1.8, 1.8, 1]            # g/cm3, fixed
    attenuation: [0.05, 0.05, 1]          # dB/wavelength, fixed
