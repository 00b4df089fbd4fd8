# wmarl: one run = algo x reward x env x train, plus a seed. Every default value lives in the
# schemas (warehouse_marl/config.py); this file picks the presets and configures Hydra.
#   wmarl train algo=ddqn reward=dual seed=3
#   wmarl sweep                    # the paper grid (sweep.grid), packed sweep.pack_size runs a job
defaults:
  - base_config
  - algo: dqn
  - reward: dual
  - env: paper
  - train: paper
  - override hydra/job_logging: stdout
  - _self_

hydra:
  help:
    app_name: wmarl
    header: |
      wmarl train [overrides]: one run.  wmarl sweep [overrides]: sweep.grid, packed.
      Examples: wmarl train algo=ddqn reward=dual seed=3 | wmarl sweep seed=0,1 train=demo
  job:
    chdir: false
  # a run writes its own resolved config.yaml; Hydra's output dir would only duplicate it
  output_subdir: null
  run:
    dir: .
  sweep:
    dir: ${results_dir}/${name}/_hydra/${now:%Y-%m-%d_%H-%M-%S}
    subdir: pack${pack}
