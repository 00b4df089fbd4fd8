# @package reward
# The Dual Segmented Reward Model with the cooperative relationship (eq. 11: each delivery pays
# max_reward / N to every robot, the team average of eq. 2), the alternative section 4.3 rejects in
# favour of mixed. Its task reward is the cooperative sparse one (0.5 each for 2 robots); compare
# runs across relationships by deliveries. reward.model=sparse gives the cooperative baseline.
# Segment values: OUR reconstruction, as in dual.yaml.
defaults:
  - base_reward
  - _self_

name: cooperative
model: dual
relationship: cooperative
max_reward: 1.0
rm1: {reach: 0.3, pick: 0.3, deliver: 0.3, return: 0.1}   # ours
rm2: {reach: 0.1, pick: 0.1, deliver: 0.5, return: 0.3}   # ours
lam: 0.99                  # Table 1
decay: rm1
exempt: [deliver]
switch: first_completion
max_steps: ${oc.select:env.max_steps,500}
