# @package reward
# The paper's baseline, "the algorithm itself" (section 4.5): the delivery reward alone, shared by
# the mixed relationship (eq. 12-13, w = 0.6, max_reward = 1: achiever 0.6, the other robot 0.4).
# This is also the `task` reward every model logs.
defaults:
  - base_reward
  - _self_

name: sparse
model: sparse
relationship: mixed
w: 0.6
max_reward: 1.0
max_steps: ${oc.select:env.max_steps,500}   # episode length, read by dual with switch=half_episode
