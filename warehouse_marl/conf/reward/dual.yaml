# @package reward
# Dual Segmented Reward Model (paper section 3.2.3, Algorithm 1) in the paper's setting (4.3-4.4):
# the reward schema's defaults (warehouse_marl/rewards/config.py RewardConfig, each with its
# source): mixed relationship with w = 0.6 and max_reward = 1 (achiever 0.6, the other robot 0.4),
# decay lambda = 0.99 (Table 1) on Reward Model No. 1, the switch after the first full action.
# The segment tables RM1_DEFAULT / RM2_DEFAULT are OUR reconstruction (Figure 11 is not in the
# text), chosen on tuning seeds 100-103: see that module's docstring.
defaults:
  - /reward_schema@_here_
  - _self_

name: dual
