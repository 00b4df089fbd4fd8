# @package reward
# RWARE's RewardType.TWO_STAGE as a reward model: 0.5 x max_reward on delivery and 0.5 x max_reward
# on returning the shelf to a slot, paid to the robot itself (RWARE: individual). Unlike RWARE it
# goes through the partial-action FSM, so each half pays at most once per cycle (eq. 10).
# Its task reward is then the individual sparse one (1 per delivery); set relationship=mixed to log
# the paper's task scale.
defaults:
  - /reward_schema@_here_
  - _self_

name: two_stage
model: two_stage
relationship: individual
