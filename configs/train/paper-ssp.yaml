# Training on configs/paper-ssp.yaml's dataset (Table 2's grid, a sound-speed profile drawn per
# environment): the paper's schedule unchanged, so that the profile prior is the one difference.
base: paper.yaml
