"""The reward models of section 3, vectorised over [B envs, N agents].

- `sparse`: the delivery reward alone, shared by the relationship type (eq. 11-13). The paper's
  "algorithm itself" baseline; it is also the `task` reward every model reports.
- `segmented`: one table over the partial actions (eq. 9, 10).
- `dual`: the Dual Segmented Reward Model (Algorithm 1): Reward Model No. 1 until the switch, then
  No. 2; eq. 14 scales the decayed segments by lam**m.
- `two_stage`: RWARE's TWO_STAGE reward as a named model (0.5 x max_reward on delivery, 0.5 x
  max_reward on the return), through the same FSM (so it is paid once per cycle).

Pricing of a step: the FSM (`fsm.py`) says which segments each agent earned and which reward model
prices its cycle; a segment pays `table[segment] * lam**m` (decayed) or `table[segment]` (exempt);
the delivery's value is then split by the relationship type, everything else goes to the agent.

The eq. 10 bound, with our rule that the delivery value is a team pot split by the relationship
(achiever share `a`, each other agent `o`: individual 1/0, cooperative 1/N each, mixed w and
(1-w)/(N-1)): per episode, with c_i the completions of agent i,

    sum_i shaped_i <= max_reward * sum_i (c_i + 1)                         (the team)
    shaped_i      <= max_reward * (c_i + 1) + o * max_reward * sum_{j != i} (c_j + 1)

because every cycle earns each segment at most once, is priced by one table summing to at most
max_reward, and each agent has at most c_i + 1 cycles (the last one unfinished). Under the
individual relationship (o = 0) this is the literal per-agent bound max_reward * (c_i + 1). The
`sparse` model pays every delivery the sim reports (it *is* the task reward), so its bound is in
deliveries, not completions.

Our reading of eq. 14's undecayed last partial action r_n: the delivery, not the return, although
the return is the 4th segment of section 4.2. Eq. 9-10 and 14 are written for the full action of
section 3.2.1 ("moves to the pod, takes the object, and delivers it to the final destination"),
whose last partial action is the goal achievement; it carries the task reward and the relationship
split (eq. 12-13). Keeping it undecayed makes RM1 converge to a delivery reward as lam**m -> 0;
decaying it instead would, late in training, pay a first-cycle robot for returning trays but
nothing for delivering them. `exempt: [return]` gives the literal reading.

Switch timing (Algorithm 1, c-3): the step that completes the first full action is still priced by
RM1 (the agent had not completed when it acted); RM2 prices the next cycle. A cycle is priced by
the model active when it earned its first segment (see `fsm.py`), so a `half_episode` switch takes
effect for each agent at its next cycle.

`m` is the number of episodes the env has completed (its run's episode index, eq. 14): it advances
in `reset` for envs that have stepped since their last reset.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from warehouse_marl.rewards.config import (
    SEGMENTS,
    TWO_STAGE_FRACTIONS,
    RewardConfig,
    coerce_config,
    table_array,
    validate_config,
)
from warehouse_marl.rewards.fsm import (
    SEG_DELIVER,
    SEG_PICK,
    SEG_REACH,
    SEG_RETURN,
    PartialActionFSM,
)
from warehouse_marl.rewards.relationship import share_weights, split_delivery
from warehouse_marl.sim.events import DELIVERED

RM1, RM2 = 0, 1
_STATE_VERSION = 1


class RewardOut(NamedTuple):
    """One step's rewards: `shaped` (learnt from), `task` (what `sparse` pays), `completions`."""

    shaped: np.ndarray  # float32 [B, N]
    task: np.ndarray  # float32 [B, N]
    completions: np.ndarray  # int64 [B, N], full actions completed this step (0/1)


class RewardModel:
    """Stateful reward model: call once per env step, then `reset(done)` for envs that ended."""

    def __init__(
        self,
        cfg: RewardConfig | Mapping[str, Any],
        n_envs: int,
        n_agents: int,
        total_episodes: int | None = None,
    ) -> None:
        cfg = validate_config(coerce_config(cfg), n_agents=n_agents, total_episodes=total_episodes)
        if isinstance(n_envs, bool) or not isinstance(n_envs, int | np.integer) or n_envs < 1:
            raise ValueError(f"n_envs = {n_envs!r}: must be an int >= 1")
        self.cfg = cfg
        self.n_envs = int(n_envs)
        self.n_agents = int(n_agents)
        self.total_episodes = None if total_episodes is None else int(total_episodes)
        self.lam = float(cfg.lam)
        self.w = float(cfg.w)
        self.max_reward = float(cfg.max_reward)
        self.self_share, self.other_share = share_weights(cfg.relationship, self.w, self.n_agents)

        # Row RM1 / RM2 of the pricing tables and of the "decays under eq. 14" masks.
        exempt = np.array([s in cfg.exempt for s in SEGMENTS])
        if cfg.model == "dual":
            tables = [table_array(cfg, "rm1"), table_array(cfg, "rm2")]
            decays = [cfg.decay in ("rm1", "both"), cfg.decay == "both"]
        elif cfg.model == "segmented":
            tables = [table_array(cfg, "segments")] * 2
            decays = [cfg.decay in ("rm1", "both")] * 2
        elif cfg.model == "two_stage":
            tables = [[self.max_reward * TWO_STAGE_FRACTIONS[s] for s in SEGMENTS]] * 2
            decays = [False, False]
        else:  # sparse: no table, the task reward itself
            tables = [[0.0] * len(SEGMENTS)] * 2
            decays = [False, False]
        self.tables = np.array(tables, dtype=np.float64)  # [2, 4]
        self.decayed = np.array(decays)[:, None] & ~exempt[None, :]  # [2, 4]

        self.fsm = PartialActionFSM(self.n_envs, self.n_agents)
        self._m = np.zeros(self.n_envs, dtype=np.int64)
        self._begun = np.zeros(self.n_envs, dtype=bool)
        self._t = np.zeros(self.n_envs, dtype=np.int64)  # steps of the current episode

    # ---- read-only views for logging -------------------------------------------------------
    @property
    def m(self) -> np.ndarray:
        """Episodes completed so far, per env (eq. 14's m)."""
        return self._m.copy()

    @property
    def completions_in_episode(self) -> np.ndarray:
        """Full actions completed by each agent in its current episode [B, N]."""
        return self.fsm.completions.copy()

    @property
    def stage(self) -> np.ndarray:
        """FSM stage per agent [B, N] (0 reach, 1 pick, 2 deliver, 3 return)."""
        return self.fsm.stage.copy()

    @property
    def active_rm(self) -> np.ndarray:
        """The reward model (0 = RM1, 1 = RM2) that would price a cycle starting next step."""
        return self._rm_now(self._t + 1)

    # ---- the step ------------------------------------------------------------------------------
    def _rm_now(self, t: np.ndarray) -> np.ndarray:
        """Algorithm 1's model choice per agent for a step numbered `t` (1-based) in its episode."""
        shape = (self.n_envs, self.n_agents)
        if self.cfg.model != "dual":
            return np.zeros(shape, dtype=np.int8)
        if self.cfg.switch == "first_completion":
            # Algorithm 1 (c-3): RM1 until the agent completes a full action in the episode.
            return (self.fsm.completions > 0).astype(np.int8)
        if self.cfg.switch == "half_episode":
            second = t > self.cfg.max_steps / 2
        else:  # half_training
            assert self.total_episodes is not None
            second = self._m >= self.total_episodes / 2
        return np.broadcast_to(second[:, None], shape).astype(np.int8)

    def __call__(self, events: np.ndarray, sim_rewards: np.ndarray | None = None) -> RewardOut:
        """Rewards for one step of every env, from the sim's event flags [B, N].

        `sim_rewards` is accepted for the contract and checked for shape only: every reward here is
        derived from the events, so it does not depend on the sim's own `reward_type`.
        """
        ev = np.asarray(events)
        shape = (self.n_envs, self.n_agents)
        if ev.shape != shape or not np.issubdtype(ev.dtype, np.integer):
            raise ValueError(
                f"events must be an integer array of shape {shape}, got {ev.dtype} {ev.shape}"
            )
        if sim_rewards is not None and np.shape(sim_rewards) != shape:
            raise ValueError(f"sim_rewards must have shape {shape}, got {np.shape(sim_rewards)}")
        ev = ev.astype(np.uint8)
        self._t += 1
        self._begun[:] = True
        if not ev.any():
            # Most steps raise no event: nothing is earned, the FSM does not move (hot path).
            zero = np.zeros(shape, dtype=np.float32)
            return RewardOut(zero, zero.copy(), np.zeros(shape, dtype=np.int64))

        delivered = ((ev & DELIVERED) != 0).astype(np.float64)
        task = split_delivery(self.max_reward * delivered, self.self_share, self.other_share)

        earned, completed, rm_used = self.fsm.step(ev, self._rm_now(self._t))
        if self.cfg.model == "sparse":
            shaped = task
        else:
            values = self.tables[rm_used]  # [B, N, 4]
            decay = self.lam ** self._m.astype(np.float64)  # eq. 14: lambda^m
            scale = np.where(self.decayed[rm_used], decay[:, None, None], 1.0)
            pay = earned * values * scale  # eq. 14 (r_ij * lambda^m, exempt r_in undecayed)
            own = pay[..., SEG_REACH] + pay[..., SEG_PICK] + pay[..., SEG_RETURN]
            shaped = own + split_delivery(pay[..., SEG_DELIVER], self.self_share, self.other_share)
        return RewardOut(
            shaped.astype(np.float32), task.astype(np.float32), completed.astype(np.int64)
        )

    def reset(self, env_mask: np.ndarray, count_episode: bool = True) -> None:
        """A new episode starts in the masked envs; their m advances if they had stepped.

        `count_episode=False` starts an episode that does not count towards m (evaluation on a
        copy of the training model: it must price with the training episode's lambda^m).
        """
        mask = np.asarray(env_mask, dtype=bool)
        if mask.shape != (self.n_envs,):
            raise ValueError(f"env_mask must have shape ({self.n_envs},), got {mask.shape}")
        if count_episode:
            self._m += mask & self._begun
        self._begun[mask] = False
        self._t[mask] = 0
        self.fsm.reset(mask)

    # ---- checkpoints -------------------------------------------------------------------------
    def _arrays(self) -> dict[str, np.ndarray]:
        """The state arrays (all with a leading env axis), by state-dict key."""
        f = self.fsm
        return {
            "m": self._m,
            "begun": self._begun,
            "t": self._t,
            "stage": f.stage,
            "paid": f.paid,
            "cycle_rm": f.cycle_rm,
            "completions": f.completions,
        }

    def _header(self) -> dict[str, Any]:
        return {"version": _STATE_VERSION, "model": self.cfg.model, "n_agents": self.n_agents}

    def _check_header(self, state: Mapping[str, Any], keys: dict[str, Any]) -> None:
        for key, want in keys.items():
            if state.get(key) != want:
                raise ValueError(
                    f"reward state {key} = {state.get(key)!r}, this model has {want!r}"
                )

    @staticmethod
    def _put(dst: np.ndarray, key: str, value: Any) -> None:
        a = np.asarray(value, dtype=dst.dtype)
        if a.shape != dst.shape:
            raise ValueError(f"reward state {key} has shape {a.shape}, expected {dst.shape}")
        dst[...] = a

    def state_dict(self) -> dict[str, Any]:
        """Everything a resumed run needs to continue identically (JSON-able), for all envs."""
        state = {**self._header(), "n_envs": self.n_envs}
        state.update({k: a.tolist() for k, a in self._arrays().items()})
        return state

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore `state_dict()`; refuses a state of another model or shape."""
        self._check_header(state, {**self._header(), "n_envs": self.n_envs})
        for key, dst in self._arrays().items():
            self._put(dst, key, state[key])

    def env_state_dict(self, env: int) -> dict[str, Any]:
        """One env's state (JSON-able): a run's checkpoint, independent of how runs are packed."""
        state = self._header()
        state.update({k: a[env].tolist() for k, a in self._arrays().items()})
        return state

    def load_env_state_dict(self, env: int, state: Mapping[str, Any]) -> None:
        """Restore `env_state_dict()` into env `env` (possibly another index or pack size)."""
        if not 0 <= env < self.n_envs:
            raise ValueError(f"env = {env}: must be in [0, {self.n_envs})")
        self._check_header(state, self._header())
        for key, dst in self._arrays().items():
            self._put(dst[env : env + 1], key, [state[key]])


def make_reward_model(
    cfg: RewardConfig | Mapping[str, Any],
    n_envs: int,
    n_agents: int,
    total_episodes: int | None = None,
) -> RewardModel:
    """Build a validated reward model for `n_envs` envs of `n_agents` robots.

    `total_episodes` (episodes per run) is needed only by `switch: half_training`.
    """
    return RewardModel(cfg, n_envs, n_agents, total_episodes=total_episodes)
