"""Dataclass schemas behind the Hydra config groups (`conf/algo`, `conf/env`, `conf/train`).

Every YAML file of a group starts from its schema (`defaults: [base_<group>, _self_]`), so a typo'd
key or a wrong type is refused by Hydra with its own message instead of being silently ignored.
The reward group's schema lives with the reward models (`warehouse_marl.rewards.config`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omegaconf import MISSING


@dataclass
class EnvConfig:
    """The warehouse: a named layout (`paper`, `tiny`, ...) or an RWARE layout string."""

    name: str = MISSING
    layout: str = MISSING
    n_agents: int = 2
    max_steps: int = 500  # RWARE's registered default episode length
    request_queue_size: int | None = (
        None  # None: one request per agent (RWARE's "normal" difficulty)
    )
    sensor_range: int = 1  # 71-float observations, as RWARE's default
    sim_reward: str = (
        "individual"  # RWARE reward the sim pays; models above it decide what agents see
    )
    time_limit: str = "truncate"  # "truncate" bootstraps through the step limit; "done" is RWARE's


@dataclass
class AlgoConfig:
    """IQL with DQN or Double DQN. Values the paper leaves open carry their source in the YAML."""

    name: str = MISSING
    double: bool = False  # eq. 7 (DQN) vs eq. 8 (Double DQN): the only difference
    lr: float = 0.0008  # paper Table 1
    gamma: float = 0.99  # paper Table 1
    hidden: list[int] = field(default_factory=lambda: [64, 64])
    batch_size: int = 32
    buffer_size: int = 100_000
    learning_starts: int = 10_000
    train_freq: int = 10
    target_update: int = 1_000
    tau: float = 1.0
    eps_start: float = 1.0
    eps_end: float = 0.05
    eps_fraction: float = 0.5
    loss: str = "mse"  # eq. 5; "huber" as an option
    max_grad_norm: float = 10.0
    share_params: bool = False
    # options beyond the paper (all off in dqn / ddqn); sources in conf/algo/*_plus.yaml
    n_step: int = 1  # n-step return in eq. 7 / 8 (1 = the paper's one-step target)
    dueling: bool = False  # dueling head Q = V + A - mean A (Wang et al. 2016)
    layer_norm: bool = False  # LayerNorm after each hidden layer (Ba et al. 2016)
    agent_id: bool = False  # one-hot robot index appended to the observation (EPyMARL)
    normalize_obs: bool = False  # coordinates scaled to [0, 1] (the other features are 0/1)
    adam_eps: float = 1e-8  # torch's Adam default
    action_gap: float = 0.0  # advantage learning alpha (Bellemare et al. 2016); 0 = off


@dataclass
class TrainConfig:
    """Scale of a run and its bookkeeping."""

    name: str = MISSING
    total_steps: int = 1_000_000
    eval_every: int = 50_000
    eval_episodes: int = 5
    checkpoint_every: int = 50_000
    device: str = "cpu"
    torch_threads: int = 1
    progress: bool = True
    tensorboard: bool = False  # also log the CSVs' scalars to TensorBoard (train/tensorboard.py)


@dataclass
class SweepConfig:
    """What `wmarl sweep` expands: the cartesian product of `grid`, cut into packs."""

    grid: dict[str, list[Any]] = field(
        default_factory=lambda: {
            "algo": ["dqn", "ddqn"],
            "reward": ["sparse", "dual"],
            "seed": [0, 1, 2, 3, 4],
        }
    )
    pack_size: int = 20


@dataclass
class RunConfig:
    algo: AlgoConfig = MISSING
    env: EnvConfig = MISSING
    reward: Any = MISSING
    train: TrainConfig = MISSING
    sweep: SweepConfig = field(default_factory=SweepConfig)
    seed: int = 0
    name: str = "runs"  # results/<name>/<run> ; a sweep is one name
    run: str = "${algo.name}-${reward.name}-s${seed}"
    results_dir: str = "results"
    resume: bool = True
    pack: int | None = None  # set by `wmarl sweep` on each launcher job


def cfg_value(cfg: Any, dotted: str) -> Any:
    """The value at a dotted key of a config (subtrees as plain containers; None when absent)."""
    from omegaconf import OmegaConf

    v = OmegaConf.select(cfg, dotted)
    return OmegaConf.to_container(v, resolve=True) if OmegaConf.is_config(v) else v


def compose_config(overrides: list[str] | None = None):
    """The run config `wmarl train <overrides>` would use, composed outside a Hydra app
    (benchmarks, scripts, tests and `wmarl sweep`'s planning step)."""
    from hydra import compose, initialize_config_module

    register_configs()
    with initialize_config_module("warehouse_marl.conf", version_base="1.3"):
        return compose(config_name="config", overrides=list(overrides or []))


def register_configs() -> None:
    """Put the schemas in Hydra's ConfigStore (idempotent)."""
    from hydra.core.config_store import ConfigStore

    from warehouse_marl.rewards.config import register_configs as register_reward

    cs = ConfigStore.instance()
    cs.store(name="base_config", node=RunConfig)
    cs.store(group="algo", name="base_algo", node=AlgoConfig)
    cs.store(group="env", name="base_env", node=EnvConfig)
    cs.store(group="train", name="base_train", node=TrainConfig)
    register_reward(cs)
