# Scaling curves on the mini grid (python -m oceanloc sweep --sweep mini-scaling --data out/mini/data
# --out out/scaling, then python -m oceanloc scaling --runs out/scaling --out docs/mini/scaling):
# ResNet50-1 and ResNet50-2-2-R at three widths of the Table 1 class (layers [1, 1, 1, 1]) and three
# budgets each, every run its own full warm-up and cosine schedule (not points along one run), the
# mini recipe otherwise (configs/train/mini.yaml).
config: mini
models: [ResNet50-1, ResNet50-2-2-R]
variants:
  w8-b1:  {model: {width: 8},  schedule: {epochs: {interval: 0.01, range: 0.025}}}
  w8-b2:  {model: {width: 8},  schedule: {epochs: {interval: 0.03, range: 0.05}}}
  w8-b3:  {model: {width: 8},  schedule: {epochs: {interval: 0.06, range: 0.1}}}
  w16-b1: {model: {width: 16}, schedule: {epochs: {interval: 0.01, range: 0.025}}}
  w16-b2: {model: {width: 16}, schedule: {epochs: {interval: 0.03, range: 0.05}}}
  w16-b3: {model: {width: 16}, schedule: {epochs: {interval: 0.06, range: 0.1}}}
  w32-b1: {model: {width: 32}, schedule: {epochs: {interval: 0.01, range: 0.025}}}
