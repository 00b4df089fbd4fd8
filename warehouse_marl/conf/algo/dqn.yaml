# IQL with DQN (eq. 7). The paper gives lr and gamma (Table 1); the rest is ours, with its anchor.
defaults:
  - base_algo
  - _self_

name: dqn
double: false            # eq. 7: y = r + gamma * max_a' Q_target(s', a')
lr: 0.0008               # paper Table 1
gamma: 0.99              # paper Table 1
hidden: [64, 64]         # EPyMARL / marl-book IQL hidden width 64
batch_size: 32           # EPyMARL batch size 32
buffer_size: 100000      # CleanRL uses 10k for 500k steps; 100k keeps rare early deliveries longer
learning_starts: 10000   # CleanRL dqn.py learning_starts
train_freq: 10           # CleanRL dqn.py train_frequency
target_update: 1000      # CleanRL dqn.py: 500 steps at tau 1; we update 2x less often for 1M-step runs
tau: 1.0                 # hard target copy (CleanRL default)
eps_start: 1.0           # CleanRL start_e
eps_end: 0.05            # CleanRL end_e (EPyMARL epsilon_finish 0.05)
eps_fraction: 0.5        # CleanRL exploration_fraction: linear decay over the first half of training
loss: mse                # eq. 5 (squared TD error); "huber" as an option
max_grad_norm: 10.0      # EPyMARL grad_norm_clip 10, per network
share_params: false      # IQL: one network per robot (DESIGN.md); true = one per run, shared by robots
