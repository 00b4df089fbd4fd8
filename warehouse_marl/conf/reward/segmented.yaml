# @package reward
# One Segmented Reward Model (section 3.2.3 item 1: the full action's reward divided over its
# partial actions, eq. 9-10), without the dual switch and without decay: the ablation of `dual`.
# Its table is SEGMENTED_DEFAULT (warehouse_marl/rewards/config.py; OUR choice, the paper gives
# none); the deliver value is a team pot split by the mixed relationship.
defaults:
  - /reward_schema@_here_
  - _self_

name: segmented
model: segmented
decay: none                # reward.decay=rm1 applies eq. 14 to this table (deliver exempt)
