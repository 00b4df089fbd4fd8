# IQL with Double DQN (eq. 8): the same learner as dqn.yaml with one flag changed.
defaults:
  - dqn
  - _self_

name: ddqn
double: true             # eq. 8: y = r + gamma * Q_target(s', argmax_a' Q_online(s', a'))
