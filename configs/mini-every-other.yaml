# The mini reproduction's former grid, kept for the comparison that replaced it (configs/mini.yaml,
# configs/sweeps/mini-grid.yaml): every other value of each Table 2 axis (the same spans, the values
# Table 2 has), 2,880 environments, 16.5 million samples.
# Positions, validation and test environments, labels and models are the paper's (base file).
base: paper.yaml

n_environments: 2880          # 6 x 4 x 6 x 2 x 2 x 5 (x 1 x 1)

grid:
  water:
    depth:       [68.0, 73.0, 6]          # m, every 1 m (Table 2: every 0.5 m)
  sediment:
    thickness:   [2.0, 26.0, 4]           # m, every 8 m (Table 2: 4 m)
    speed:       [1550.0, 1650.0, 6]      # m/s, every 20 m/s (10)
    density:     [1.55, 1.70, 2]          # g/cm3, the extremes
    attenuation: [0.01, 0.10, 2]          # dB/wavelength, the extremes
  basement:
    speed:       [1650.0, 1890.0, 5]      # m/s, every 60 m/s (30)
    density:     [1.8, 1.8, 1]            # g/cm3
    attenuation: [0.05, 0.05, 1]          # dB/wavelength

generate:
  seed: 0
  envs_per_shard: 96                     # 30 groups x 7 blocks
  snr_db: [5, 10, 15, 20]
  noise_realizations: 1
