"""`policy.pt`: a run's trained policy alone, small and safe to share.

Written beside `checkpoints/last.pt` at every checkpoint (so also at the end of a run), it holds
what `wmarl eval` and `wmarl render` need and nothing to resume training with (no replay, no
optimiser, no target network): about 75 kB for a run of two 64x64 networks, where last.pt is
megabytes. Contents, plain data read with `weights_only=True` (train/safe_io.py):

    format: "wmarl-policy", version: 1
    run, step            the run's name and the env step of these weights
    config               the run's resolved config (YAML text)
    learner              the run's networks as `BatchedDQN.state_dict(runs=[r])` keys:
                         online [nets_per_run, P], layer_sizes, n_agents, share_params, seeds;
                         `online` holds the weights greedy evaluation acts with: the online
                         ones, or with `algo.eval_ema` > 0 their average (last.pt keeps both)
    reward               the reward model's state of this run (its episode count m prices
                         evaluation episodes as training's evaluation does)

Networks are rebuilt from the config through the trainer's own factory (`build.make_learner`),
then the weights are loaded with `BatchedDQN.load_state_dict`, which checks their shape: any
network option of the config is rebuilt the way training built it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from warehouse_marl.agents import BatchedDQN
from warehouse_marl.config import upgrade_config
from warehouse_marl.sim import VecWarehouse
from warehouse_marl.train import safe_io
from warehouse_marl.train.build import RewardGroups, make_learner, make_rewards, make_sim
from warehouse_marl.train.results import ResultsError

FORMAT, VERSION = "wmarl-policy", 1
POLICY_FILE = "policy.pt"
# the keys of BatchedDQN.state_dict that make the greedy policy (the rest only serve training)
LEARNER_KEYS = ("online", "layer_sizes", "n_agents", "share_params", "seeds")


class PolicyError(ResultsError):
    """A run directory without a usable policy.pt (missing, refused, or not fitting its config)."""


def policy_path(run_dir: Path) -> Path:
    return Path(run_dir) / POLICY_FILE


def save_policy(
    run_dir: Path, cfg: DictConfig, step: int, learner_state: dict, reward_state: dict
) -> Path:
    """Write `<run_dir>/policy.pt` atomically from one run's learner and reward-model states
    (`BatchedDQN.state_dict(runs=[r])`, `RewardModel.env_state_dict(j)`)."""
    path = policy_path(run_dir)
    safe_io.save(
        path,
        {
            "format": FORMAT,
            "version": VERSION,
            "run": str(cfg.run),
            "step": int(step),
            "config": OmegaConf.to_yaml(cfg, resolve=True),
            "learner": {k: learner_state[k] for k in LEARNER_KEYS} | acted_weights(learner_state),
            "reward": reward_state,
        },
    )
    return path


def acted_weights(learner_state: dict) -> dict:
    """`{"online": ...}` replaced by the averaged weights where the run keeps them (eval_ema)."""
    avg = learner_state.get("average")
    return {} if avg is None else {"online": avg}


@dataclasses.dataclass
class PolicyFile:
    """A loaded policy.pt."""

    path: Path
    cfg: DictConfig
    run: str
    step: int
    learner: dict[str, Any]
    reward: dict[str, Any]

    def make_sim(self, copies: int = 1, autoreset: bool = True) -> VecWarehouse:
        """The run's simulator with `copies` envs."""
        return make_sim(self.cfg.env, copies, autoreset=autoreset)

    def make_learner(self, copies: int = 1) -> BatchedDQN:
        """A learner of `copies` runs, each holding this policy's networks (greedy `act`).

        Built by the trainer's factory from the config; the weights go through
        `BatchedDQN.load_state_dict`, so a network that does not fit the config is refused.
        """
        learner = make_learner([self.cfg] * copies, self.make_sim(1))
        state = learner.state_dict(runs=[0])  # a fresh run's buffers, then this policy's weights
        state.update(self.learner)
        state["target"] = state["average"] = self.learner["online"]
        try:
            for r in range(copies):
                learner.load_state_dict(state, runs=[r])
        except (KeyError, ValueError, RuntimeError, TypeError) as e:
            raise PolicyError(f"{self.path} does not fit its config ({e})") from None
        return learner

    def make_rewards(self, sim: VecWarehouse) -> RewardGroups:
        """The run's reward model over every env of `sim`, each at the policy's state (its m)."""
        rewards = make_rewards([self.cfg] * sim.n_envs, sim)
        try:
            for r in range(sim.n_envs):
                model, j = rewards.locate(r)
                model.load_env_state_dict(j, self.reward)
        except (KeyError, ValueError, TypeError) as e:
            raise PolicyError(f"{self.path}: reward state does not fit its config ({e})") from None
        return rewards


def load_policy(run_dir_or_file: Path) -> PolicyFile:
    """Read `<run_dir>/policy.pt` (or a policy file given directly) with `weights_only=True`.

    Raises PolicyError with one line when it is missing, refused or not a policy file.
    """
    p = Path(run_dir_or_file)
    path = p if p.is_file() else policy_path(p)
    if not p.exists():
        raise PolicyError(f"{p} does not exist")
    if not path.is_file():
        raise PolicyError(
            f"{p} is not a run directory with a policy: no {POLICY_FILE} in it"
            " (wmarl train writes one at every checkpoint and at the end)"
        )
    try:
        obj = safe_io.load(path)
    except ResultsError as e:
        raise PolicyError(str(e)) from None
    if not isinstance(obj, dict) or obj.get("format") != FORMAT:
        raise PolicyError(f"{path} is not a wmarl policy file")
    if obj.get("version") != VERSION:
        raise PolicyError(f"{path} has policy format version {obj.get('version')}, not {VERSION}")
    try:
        cfg = upgrade_config(OmegaConf.create(obj["config"]))  # today's key names
        run, step = str(obj["run"]), int(obj["step"])
        return PolicyFile(path, cfg, run, step, obj["learner"], obj["reward"])
    except Exception as e:
        raise PolicyError(f"{path} is not a complete policy file ({type(e).__name__})") from None
