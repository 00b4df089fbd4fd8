# wmarl: one run = algo x reward x env x train, plus a seed.
#   wmarl train algo=ddqn reward=dual seed=3
#   wmarl sweep                    # the paper grid (sweep.grid below), packed sweep.pack_size runs a job
defaults:
  - base_config
  - algo: dqn
  - reward: dual
  - env: paper
  - train: paper
  - override hydra/job_logging: stdout
  - _self_

seed: 0
name: ${train.name}          # results/<name>/<run>
run: ${algo.name}-${reward.name}-s${seed}
results_dir: results
resume: true

sweep:
  # The paper's grid (section 4.5): {DQN, DDQN} x {algorithm itself, Dual Segmented Reward Model} x 5.
  grid:
    algo: [dqn, ddqn]
    reward: [sparse, dual]
    seed: [0, 1, 2, 3, 4]
  pack_size: 20              # runs trained together in one process (1 = plain Hydra multirun)

hydra:
  help:
    app_name: wmarl
    header: |
      wmarl train [overrides]: one run.  wmarl sweep [overrides]: sweep.grid, packed.
      Examples: wmarl train algo=ddqn reward=dual seed=3 | wmarl sweep seed=0,1 train=demo
      (base_* entries are the schemas behind each group, not options to pick)
  job:
    chdir: false
  # a run writes its own resolved config.yaml; Hydra's output dir would only duplicate it
  output_subdir: null
  run:
    dir: .
  sweep:
    dir: ${results_dir}/${name}/_hydra/${now:%Y-%m-%d_%H-%M-%S}
    subdir: pack${pack}
