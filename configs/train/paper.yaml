# Training of the nine models as the paper ran it (Sec. III C, Table 1, Fig. 6); read by
# train.config.load_train_config. The models themselves (names, intervals, classes) are the
# dataset's: the model table of the grid config it was generated from.
model:                          # Table 1 (train/resnet1d.py)
  layers: [3, 4, 6, 3]          # bottlenecks per stage
  width: 64                     # filters of conv1 and the first stage (x4 expansion)
  strides: [2, 1, 2, 2, 2]      # conv1, then each stage (the paper gives none; see resnet1d.py)

schedule:
  batch_size: 384               # global, over every rank (Sec. III C)
  epochs:                       # an epoch is the model's sample count in the dataset's manifest
    interval: 1.5               # ResNet50-1
    range: 10                   # ResNet50-2-x-R
    depth: 2                    # ResNet50-2-x-D
  max_steps: null               # the schedule as it is

optimizer:                      # the paper names none: AdamW, linear warm-up, cosine decay
  lr: 1.0e-3                    # peak learning rate
  weight_decay: 1.0e-4
  warmup_fraction: 0.01         # of the schedule's steps
  min_lr_fraction: 0.01         # the cosine ends at this fraction of lr

loss:                           # Eq. 12, the cross-entropy over the model's classes
  label_smoothing: 0.0          # the paper's one-hot targets; > 0 mixes that fraction of uniform into them

validation:                     # eval/validation.tar, cut to the model's interval
  every_n_steps: 5000           # an epoch is up to 2 million steps
  batch_size: 1024

checkpoint:
  every_n_steps: 2000           # last.ckpt, to resume from; best.ckpt follows val_loss

loader:                         # datagen.stream
  workers: 6                    # DataLoader processes per rank (bench/train.py: samples/s each)
  buffer: 65536                 # samples in each worker's shuffle buffer
  open_shards: 16               # shards each worker reads at once
  errors: raise                 # a bad shard stops training (or: skip, counted and logged)
  seed: 0
  features: loader              # Eqs. 2-4 in the loader workers, or `device`: on the GPU, when the workers are the bound

augment:                        # off: the paper trained on noiseless replicas
  snr_db: null                  # [lo, hi] dB: Eq. 13 noise at a per-sample SNR drawn in it
  spectrum: false               # a random source spectrum per sample

trainer:                        # Lightning Trainer arguments; --trainer.KEY overrides each
  accelerator: auto
  devices: auto
  num_nodes: 1
  strategy: auto                # ddp whenever there is more than one process
  precision: auto               # bf16-mixed on GPUs and CPUs with native bf16, else 32-true
