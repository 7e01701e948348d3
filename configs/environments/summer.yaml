# The baseline seabed under a summer thermocline: warm mixed layer, thermocline 15-35 m, cold bottom water.
water:
  depth: 70.0                                                        # m
  ssp: [[0.0, 1520.0], [15.0, 1520.0], [35.0, 1480.0], [70.0, 1478.0]]  # (depth m, m/s)
  density: 1.0                                                       # g/cm3
sediment: {thickness: 12.0, speed: 1620.0, density: 1.6, attenuation: 0.02}
basement: {speed: 1800.0, density: 1.8, attenuation: 0.05}
receiver_height: 0.2
