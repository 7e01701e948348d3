# The sensitivity baseline of Niu et al. 2019, Sec. III B, with isovelocity water.
water:
  depth: 70.0                            # m
  ssp: [[0.0, 1480.0], [70.0, 1480.0]]   # (depth m, sound speed m/s), linear between points
  density: 1.0                           # g/cm3
sediment: {thickness: 12.0, speed: 1620.0, density: 1.6, attenuation: 0.02}  # m, m/s, g/cm3, dB/wavelength
basement: {speed: 1800.0, density: 1.8, attenuation: 0.05}                   # fluid halfspace
receiver_height: 0.2                     # m above the bottom
