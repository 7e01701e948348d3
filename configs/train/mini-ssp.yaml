# Training on configs/mini-ssp.yaml's dataset (a sound-speed profile drawn per environment): the mini
# recipe unchanged, so that a model trained on mini-ssp and one trained on mini differ only in the
# water columns their replicas saw (configs/sweeps/mini-ssp.yaml measures exactly that).
base: mini.yaml
