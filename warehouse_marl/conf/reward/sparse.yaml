# @package reward
# The paper's baseline, "the algorithm itself" (section 4.5): the delivery reward alone, shared by
# the mixed relationship (eq. 12-13, w = 0.6, max_reward = 1: achiever 0.6, the other robot 0.4).
# This is also the `task` reward every model logs.
defaults:
  - /reward_schema@_here_
  - _self_

name: sparse
model: sparse
