# @package reward
# One Segmented Reward Model (section 3.2.3 item 1: the full action's reward divided over its
# partial actions, eq. 9-10), without the dual switch and without decay: the ablation of `dual`.
# The values are OUR choice (the paper gives none for a single table); they sum to max_reward.
# The deliver value is a team pot split by the mixed relationship (achiever 0.24, other 0.16).
defaults:
  - base_reward
  - _self_

name: segmented
model: segmented
relationship: mixed
w: 0.6
max_reward: 1.0
segments: {reach: 0.2, pick: 0.2, deliver: 0.4, return: 0.2}   # ours
decay: none                # set rm1 to apply eq. 14 to this table (deliver exempt)
exempt: [deliver]
lam: 0.99
max_steps: ${oc.select:env.max_steps,500}   # episode length, read by dual with switch=half_episode
