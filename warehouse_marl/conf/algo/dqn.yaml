# IQL with DQN (eq. 7: y = r + gamma * max_a' Q_target(s', a')). Every value is the schema's
# (warehouse_marl/config.py AlgoConfig, each with its source): the paper's Table 1 lr and gamma.
defaults:
  - /algo_schema@_here_
  - _self_

name: dqn
