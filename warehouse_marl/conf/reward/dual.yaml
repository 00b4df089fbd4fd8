# @package reward
# Dual Segmented Reward Model (paper section 3.2.3, Algorithm 1) in the paper's setting (4.3-4.4):
# mixed relationship with w = 0.6 and max_reward = 1 (achiever 0.6, the other robot 0.4), reward
# decay lambda = 0.99 (Table 1) on Reward Model No. 1.
# The segment values are OUR reconstruction: Figure 11 (the paper's tables) is not in its text.
# RM1 weights the early partial actions (reach, pick), RM2 the late ones (deliver, return); each
# sums to max_reward (eq. 10). The deliver value is a team pot split by the relationship
# (achiever 0.42, other 0.28 in both models); reach, pick, return go to the robot alone.
# The values were picked among three candidates on tuning seeds 100-103 (never on seeds 0-4):
# see the docstring of warehouse_marl/rewards/config.py for the numbers.
defaults:
  - base_reward
  - _self_

name: dual
model: dual
relationship: mixed
w: 0.6                     # eq. 12-13, paper 4.3
max_reward: 1.0            # paper 4.3
rm1: {reach: 0.1, pick: 0.1, deliver: 0.7, return: 0.1}   # ours (Figure 11a not in the text)
rm2: {reach: 0.0, pick: 0.0, deliver: 0.7, return: 0.3}   # ours (Figure 11b not in the text)
lam: 0.99                  # eq. 14, Table 1
decay: rm1                 # Algorithm 1: "Reward Model No. 1 with Learning Decay Method"
exempt: [deliver]          # eq. 14's undecayed r_n read as the delivery (the goal achievement)
switch: first_completion   # Algorithm 1 (c-3); or half_episode / half_training
max_steps: ${oc.select:env.max_steps,500}   # used by switch=half_episode only
