# A 16-environment grid for a 2-core machine: paper.yaml with a smaller training grid. Positions
# (the 101 frequencies 100-200 Hz, so the features are the paper's), validation and test
# environments, labels and models all come from the base file.
base: paper.yaml

n_environments: 16            # 2 x 2 x 2 x 1 x 1 x 2 (x 1 x 1)

grid:                         # a subset of the Table 2 grid: extremes, or one inner value
  water:
    depth:       [68.0, 73.0, 2]          # m
  sediment:
    thickness:   [2.0, 30.0, 2]           # m
    speed:       [1550.0, 1650.0, 2]      # m/s
    density:     [1.6, 1.6, 1]            # g/cm3
    attenuation: [0.04, 0.04, 1]          # dB/wavelength
  basement:
    speed:       [1650.0, 1890.0, 2]      # m/s
    density:     [1.8, 1.8, 1]            # g/cm3
    attenuation: [0.05, 0.05, 1]          # dB/wavelength

generate:                     # datagen.plan: 4 shard groups of 4 environments x 7 range blocks
  seed: 0
  envs_per_shard: 4
  snr_db: [5, 10, 15, 20]
  noise_realizations: 4         # the paper's: tiny is the paper's config on a smaller grid
