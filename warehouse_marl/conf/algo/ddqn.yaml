# IQL with Double DQN (eq. 8): the DQN learner with one flag changed.
defaults:
  - /algo_schema@_here_
  - _self_

name: ddqn
double: true             # eq. 8: y = r + gamma * Q_target(s', argmax_a' Q_online(s', a'))
