"""The per-agent partial-action finite state machine (eq. 9, section 4.3's FSM), over [B, N].

One completion cycle is: reach the requested pod -> pick it -> deliver it -> return the tray.
The FSM decides which segments an event *earns*; the reward models decide what they pay.

Rules (why in brackets):

- Each segment is earned at most once per cycle; the paid flags re-arm only on a completion
  (RETURNED after a delivery) or an episode reset. [A shaping that repaid reach/pick after an
  undelivered drop was farmed by IQL down to ~0.03 deliveries per episode (docs/design.md).]
- DROPPED_UNDELIVERED sends the stage back to "reach" without re-arming anything: picking and
  dropping the same shelf again earns nothing until the cycle completes.
- Out of order events earn their own segment only; skipped segments are not back-paid and stay
  armed for the rest of the cycle. [Spawning under a requested shelf, or a shelf becoming
  requested while the robot stands under it, is luck, not a learnt "reach"; paying it later when the
  robot really does reach a requested shelf in the same cycle keeps the per-cycle bound.]
  - PICKED without REACHED: earns pick.
  - DELIVERED without PICKED (a shelf that became requested while carried): earns deliver, and the
    cycle can complete with the return.
- DELIVERED when the cycle has already delivered (the carried shelf was requested again while the
  robot held it at the goal): earns nothing more in the cycle. [The sim's task reward still pays
  it; only the shaping stops at one delivery per cycle.]
- RETURNED only counts after a delivery in the same cycle (the sim raises it only then; anything
  else, e.g. after an FSM reset the sim did not see, is ignored). It earns return, counts one
  completion, and re-arms the cycle.
- Several flags in one step are processed in cycle order (reach, pick, deliver, return, drop), so at
  most one cycle is paid per step.

Each cycle is priced by one reward model, the one active when the cycle earns its first segment
(`cycle_rm`). [With a mid-cycle switch (`half_episode`) a cycle could otherwise earn RM1's early
segments and RM2's late ones and exceed max_reward, breaking eq. 10.]
"""

from __future__ import annotations

import numpy as np

from warehouse_marl.sim.events import DELIVERED, DROPPED_UNDELIVERED, PICKED, REACHED, RETURNED

# Stages: what the agent is doing next.
STAGE_REACH, STAGE_PICK, STAGE_DELIVER, STAGE_RETURN = 0, 1, 2, 3
# Segment indices, in `config.SEGMENTS` order.
SEG_REACH, SEG_PICK, SEG_DELIVER, SEG_RETURN = 0, 1, 2, 3
N_SEGMENTS = 4
UNLOCKED = -1


class PartialActionFSM:
    """Stages, paid flags, cycle pricing locks and completions for every agent of every env."""

    def __init__(self, n_envs: int, n_agents: int) -> None:
        self.n_envs = n_envs
        self.n_agents = n_agents
        self.stage = np.full((n_envs, n_agents), STAGE_REACH, dtype=np.int8)
        self.paid = np.zeros((n_envs, n_agents, N_SEGMENTS), dtype=bool)
        self.cycle_rm = np.full((n_envs, n_agents), UNLOCKED, dtype=np.int8)
        self.completions = np.zeros((n_envs, n_agents), dtype=np.int64)  # in this episode

    def reset(self, env_mask: np.ndarray) -> None:
        """New episode in the masked envs: back to "reach", everything re-armed."""
        self.stage[env_mask] = STAGE_REACH
        self.paid[env_mask] = False
        self.cycle_rm[env_mask] = UNLOCKED
        self.completions[env_mask] = 0

    def step(
        self, events: np.ndarray, rm_now: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance on one step's events [B, N].

        `rm_now` [B, N] is the reward model that would price a cycle starting now. Returns
        `earned` bool [B, N, 4] (segments earned this step), `completed` bool [B, N] (full actions
        this step) and `rm_used` int [B, N] (the model pricing this step's earned segments).
        """
        ev = np.asarray(events).astype(np.uint8, copy=False)
        stage = self.stage
        earned = np.zeros_like(self.paid)

        hit = (ev & REACHED) != 0
        earned[..., SEG_REACH] = hit & ~self.paid[..., SEG_REACH]
        stage[hit & (stage == STAGE_REACH)] = STAGE_PICK

        hit = (ev & PICKED) != 0
        earned[..., SEG_PICK] = hit & ~self.paid[..., SEG_PICK]
        stage[hit & (stage != STAGE_RETURN)] = STAGE_DELIVER

        hit = (ev & DELIVERED) != 0
        earned[..., SEG_DELIVER] = hit & ~self.paid[..., SEG_DELIVER]
        stage[hit] = STAGE_RETURN

        completed = ((ev & RETURNED) != 0) & (stage == STAGE_RETURN)
        earned[..., SEG_RETURN] = completed & ~self.paid[..., SEG_RETURN]

        self.paid |= earned
        fresh = earned.any(axis=-1) & (self.cycle_rm == UNLOCKED)
        self.cycle_rm[fresh] = np.asarray(rm_now, dtype=np.int8)[fresh]
        rm_used = np.where(self.cycle_rm == UNLOCKED, rm_now, self.cycle_rm).astype(np.int8)

        # A completion re-arms the cycle (eq. 9: the next full action starts).
        stage[completed] = STAGE_REACH
        self.paid[completed] = False
        self.cycle_rm[completed] = UNLOCKED
        self.completions += completed

        hit = ((ev & DROPPED_UNDELIVERED) != 0) & (stage != STAGE_RETURN)
        stage[hit] = STAGE_REACH
        return earned, completed, rm_used
