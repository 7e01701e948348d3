# Scaling curves on the mini grid (python -m oceanloc sweep --sweep mini-scaling --data out/mini/data
# --out out/scaling, then python -m oceanloc scaling --runs out/scaling --out docs/mini/scaling):
# ResNet50-1 and ResNet50-2-2-R at three widths of the Table 1 class (layers [1, 1, 1, 1]) and two
# budgets (one at width 32, 4x the arithmetic per sample), every run its own full warm-up and cosine
# schedule (not points along one run), the mini recipe otherwise (configs/train/mini.yaml); about 16
# minutes of both cores here. More budgets per width make better fits: add b3 (interval 0.06, range
# 0.1) and beyond when the CPU-hours are there.
config: mini
models: [ResNet50-1, ResNet50-2-2-R]
variants:
  w8-b1:  {model: {width: 8},  schedule: {epochs: {interval: 0.01, range: 0.025}}}
  w8-b2:  {model: {width: 8},  schedule: {epochs: {interval: 0.03, range: 0.05}}}
  w16-b1: {model: {width: 16}, schedule: {epochs: {interval: 0.01, range: 0.025}}}
  w16-b2: {model: {width: 16}, schedule: {epochs: {interval: 0.03, range: 0.05}}}
  w32-b1: {model: {width: 32}, schedule: {epochs: {interval: 0.01, range: 0.025}}}
