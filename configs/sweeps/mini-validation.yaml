# Checkpoint selection on many environments (issue 39): ResNet50-1 and the step-2 models of the mini recipe
# (configs/train/mini.yaml) at the scaling sweep's b2 budgets, twice, the second variant choosing its
# best checkpoint on the in-prior factor of a suite of its own (environments of the prior at
# continuous positions) instead of Table 3's validation environment. The two train the same networks
# step for step, so their pair on the scored suite (another seed) is the choice of checkpoint alone:
#   python -m datagen mismatch --config mini --out out/suite-validation --samples 2048 --seed 11 --factors in-prior
#   python -m datagen mismatch --config mini --out out/suite-scaling --samples 8192 --seed 7 --factors in-prior
#   python -m oceanloc sweep --sweep mini-validation --data out/mini/data --out out/validation --mismatch out/suite-scaling --validation out/suite-validation
# fp32, as every scaling point.
config: mini
models: [ResNet50-1, ResNet50-2-2-R, ResNet50-2-2-D]
# validated every 100 steps instead of the mini's 200, so these short schedules have checkpoints to choose from
common: {trainer: {precision: 32-true}, model: {width: 16}, schedule: {epochs: {interval: 0.03, range: 0.05, depth: 0.03}},
         validation: {every_n_steps: 100}, checkpoint: {every_n_steps: 100}}
variants:
  environment: {}
  suite: {}
validated: [suite]
