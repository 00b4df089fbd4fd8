# IQL with Double DQN (eq. 8) made to learn here: `dqn_plus` with one flag changed (see there).
defaults:
  - dqn_plus
  - _self_

name: ddqn_plus
double: true             # eq. 8: y = r + gamma * Q_target(s', argmax_a' Q_online(s', a'))
