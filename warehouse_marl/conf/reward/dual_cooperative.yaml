# @package reward
# The dual model (`dual`, with its tables) under the cooperative relationship instead of mixed
# (eq. 11: each delivery pays max_reward / N to every robot, the team average of eq. 2): the
# alternative section 4.3 rejects. Not tuned for this relationship: the tables are dual's, chosen
# under mixed. Its task reward is the cooperative sparse one (0.5 each for 2 robots), so compare
# runs across relationships by deliveries; reward=sparse reward.relationship=cooperative is its
# baseline.
defaults:
  - /reward_schema@_here_
  - _self_

name: dual_cooperative
relationship: cooperative
