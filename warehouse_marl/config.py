"""The run config: dataclass schemas behind the Hydra groups, their ranges, and config comparison.

Every default lives here, once, with its source; a group's YAML file (`conf/<group>/*.yaml`) starts
from its schema (`defaults: [/<group>_schema@_here_, _self_]`) and sets only what that preset
changes. The reward group's schema lives with the reward models (`warehouse_marl.rewards.config`).
Hydra refuses a typo'd key or a wrong type with its own message; `validate_run_config` refuses the
rest (values out of range, `+key` additions) with one line naming the key, and
`check_bool_overrides` a bool key given anything but true / false (which OmegaConf would take).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, fields
from typing import Any

from omegaconf import MISSING


@dataclass
class EnvConfig:
    """The warehouse: a named layout (`paper`, `tiny`, ...) or an RWARE layout string."""

    name: str = MISSING
    layout: str = MISSING
    n_agents: int = 2  # the paper's two robots (section 4.1); RWARE's "2ag" ids
    max_steps: int = 500  # RWARE's registered episode length
    request_queue_size: int | None = None  # None: one request per agent (RWARE's "normal")
    sensor_range: int = 1  # RWARE's default: 71-float observations
    # the reward RWARE's own step pays (individual / global / two_stage); the reward models above
    # it decide what the agents learn from, so this only matters for `info` and the gym wrapper
    reward_type: str = "individual"
    time_limit: str = "truncate"  # "truncate" bootstraps through the step limit; "done" is RWARE's
    obs_time: bool = False  # not RWARE's: rows end with the step count (Pardo et al. 2018)
    obs_requests: bool = False  # not RWARE's: rows also give every requested shelf's (x, y)


@dataclass
class AlgoConfig:
    """IQL with DQN or Double DQN; the paper gives lr and gamma, the rest carries its source."""

    name: str = MISSING
    double: bool = False  # eq. 7 (DQN) vs eq. 8 (Double DQN): the only difference
    lr: float = 0.0008  # paper Table 1
    gamma: float = 0.99  # paper Table 1
    hidden: list[int] = field(default_factory=lambda: [64, 64])  # EPyMARL / marl-book IQL width 64
    batch_size: int = 32  # EPyMARL batch size 32
    buffer_size: int = 100_000  # CleanRL: 10k for 500k steps; 100k keeps rare early deliveries
    learning_starts: int = 10_000  # CleanRL dqn.py learning_starts
    train_freq: int = 10  # CleanRL dqn.py train_frequency
    target_update: int = 1_000  # CleanRL: 500 at tau 1; 2x less often for 1M-step runs
    tau: float = 1.0  # hard target copy (CleanRL default); < 1: Polyak averaging
    eps_start: float = 1.0  # CleanRL start_e
    eps_end: float = 0.05  # CleanRL end_e (EPyMARL epsilon_finish 0.05)
    eps_fraction: float = 0.5  # CleanRL exploration_fraction: linear decay over the first half
    temperature: float = 0.0  # > 0: exploit by softmax(Q / temperature), not argmax; 0 = argmax
    temperature_anneal: float = 0.0  # temperature times 1 - temperature_anneal t / T; 0 = constant
    greedy_every: int = 0  # every k-th training episode played greedily (no eps, no temp); 0 = off
    loss: str = "mse"  # eq. 5 (squared TD error); "huber" as an option
    max_grad_norm: float = 10.0  # EPyMARL grad_norm_clip 10, per network
    share_params: bool = False  # IQL: one network per robot; true: one per run, shared by robots
    # options beyond the paper (all off in dqn / ddqn); sources in conf/algo/*_plus.yaml
    n_step: int = 1  # n-step return in eq. 7 / 8 (1 = the paper's one-step target)
    dueling: bool = False  # dueling head Q = V + A - mean A (Wang et al. 2016)
    layer_norm: bool = False  # LayerNorm after each hidden layer (Ba et al. 2016)
    agent_id: bool = False  # one-hot robot index appended to the observation (EPyMARL)
    normalize_obs: bool = False  # coordinates scaled to [0, 1] (the other features are 0/1)
    adam_eps: float = 1e-8  # torch's Adam default
    action_gap: float = 0.0  # advantage learning alpha (Bellemare et al. 2016); 0 = off
    lr_anneal: float = 0.0  # lr(t) = lr (1 - lr_anneal t / T); 1 = CleanRL ppo's anneal_lr; 0 = off
    eval_ema: float = 0.0  # > 0: evaluation acts with a Polyak average of the weights; 0 = online
    recurrent: bool = False  # DRQN: the last hidden layer a GRU cell (EPyMARL's RNNAgent)
    seq_len: int = 16  # recurrent: trained rows per replayed sequence (batch_size sequences)
    burn_in: int = 8  # recurrent: rows before them that only warm the state (R2D2 burn-in)


@dataclass
class TrainConfig:
    """Scale of a run and its bookkeeping (defaults: the paper's scale, Figures 12-17's x axis)."""

    name: str = MISSING
    total_steps: int = 1_000_000  # paper Figures 12-17: 1M env steps
    eval_every: int = 50_000
    eval_episodes: int = 5
    checkpoint_every: int = 50_000
    device: str = "cpu"  # or cuda / cuda:N
    torch_threads: int = 1  # one core per pack: packs, not threads, use the other cores
    progress: bool = True  # tqdm bar on a terminal
    log_every_s: float = 60.0  # seconds between progress lines in train.log (and off a terminal)
    tensorboard: bool = False  # also log the CSVs' scalars to TensorBoard (train/tensorboard.py)


@dataclass
class SweepConfig:
    """What `wmarl sweep` expands: the cartesian product of `grid`, cut into packs."""

    # the paper's grid (section 4.5): {DQN, DDQN} x {the algorithm itself, Dual Segmented Reward
    # Model} x 5 seeds
    grid: dict[str, list[Any]] = field(
        default_factory=lambda: {
            "algo": ["dqn", "ddqn"],
            "reward": ["sparse", "dual"],
            "seed": [0, 1, 2, 3, 4],
        }
    )
    pack_size: int = 20  # runs trained together in one process (1 = one run per launcher job)
    plan: str | None = None  # set by `wmarl sweep` for its launcher jobs: the planned runs


@dataclass
class RunConfig:
    algo: AlgoConfig = MISSING
    env: EnvConfig = MISSING
    reward: Any = MISSING
    train: TrainConfig = MISSING
    sweep: SweepConfig = field(default_factory=SweepConfig)
    seed: int = 0
    name: str = "${train.name}"  # results/<name>/<run>: a sweep is one name
    run: str = "${algo.name}-${reward.name}-s${seed}"  # a sweep adds its swept keys (sweep.py)
    results_dir: str = "results"
    resume: bool = True
    pack: int | None = None  # set by `wmarl sweep` on each launcher job


# keys that may change between a run and its resumption without changing its numbers (the output,
# the thread count, the sweep around it, where its directory lives)
VOLATILE_KEYS = (
    "train.progress",
    "train.log_every_s",
    "train.tensorboard",
    "train.torch_threads",
    "pack",
    "resume",
    "sweep",
    "results_dir",
    "name",
    "run",
)
# keys renamed since results were written: committed config.yaml files are read through this
LEGACY_KEYS = {"env.sim_reward": "env.reward_type"}


class ConfigError(ValueError):
    """A run config value out of its range; the message names the key."""


def cfg_value(cfg: Any, dotted: str) -> Any:
    """The value at a dotted key of a config (subtrees as plain containers; None when absent)."""
    from omegaconf import OmegaConf

    v = OmegaConf.select(cfg, dotted)
    return OmegaConf.to_container(v, resolve=True) if OmegaConf.is_config(v) else v


# ---- validation ---------------------------------------------------------------------------------


def _is_int(v: Any) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return (_is_int(v) or isinstance(v, float)) and math.isfinite(v)


def _int_at_least(cfg: Any, key: str, lo: int) -> None:
    v = cfg_value(cfg, key)
    if not _is_int(v) or v < lo:
        raise ConfigError(f"{key} = {v!r}: must be an integer >= {lo}")


def _in_range(cfg: Any, key: str, lo: float, hi: float, lo_open=False, hi_open=False) -> None:
    v = cfg_value(cfg, key)
    ok = _is_num(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        if math.isinf(hi):
            raise ConfigError(f"{key} = {v!r}: must be {'>' if lo_open else '>='} {lo:g}")
        lb, rb = "(" if lo_open else "[", ")" if hi_open else "]"
        raise ConfigError(f"{key} = {v!r}: must be in {lb}{lo:g}, {hi:g}{rb}")


def _choice(cfg: Any, key: str, allowed: tuple[str, ...]) -> None:
    v = cfg_value(cfg, key)
    if v not in allowed:
        raise ConfigError(f"{key} = {v!r}: must be one of {', '.join(allowed)}")


def _schema_keys(cfg: Any) -> None:
    """Refuse keys the schemas do not have (Hydra lets `+key=value` add them)."""
    from warehouse_marl.rewards.config import RewardConfig

    schemas = {"algo": AlgoConfig, "env": EnvConfig, "train": TrainConfig, "sweep": SweepConfig}
    schemas["reward"] = RewardConfig
    top = {f.name for f in fields(RunConfig)}
    for key in cfg:
        if key not in top:
            raise ConfigError(f"{key}: unknown key (the run config has {', '.join(sorted(top))})")
    for group, schema in schemas.items():
        known = {f.name for f in fields(schema)}
        for key in cfg[group]:
            if key not in known:
                raise ConfigError(
                    f"{group}.{key}: unknown key ({group} has {', '.join(sorted(known))})"
                )


def _check_algo(cfg: Any) -> None:
    _in_range(cfg, "algo.lr", 0, math.inf, lo_open=True, hi_open=True)
    _in_range(cfg, "algo.gamma", 0, 1)
    _in_range(cfg, "algo.eps_start", 0, 1)
    _in_range(cfg, "algo.eps_end", 0, float(cfg.algo.eps_start))
    _in_range(cfg, "algo.eps_fraction", 0, 1)
    _in_range(cfg, "algo.temperature", 0, math.inf, hi_open=True)
    _in_range(cfg, "algo.temperature_anneal", 0, 1)
    _in_range(cfg, "algo.tau", 0, 1, lo_open=True)
    _in_range(cfg, "algo.max_grad_norm", 0, math.inf, lo_open=True, hi_open=True)
    for key in ("batch_size", "buffer_size", "train_freq", "target_update"):
        _int_at_least(cfg, f"algo.{key}", 1)
    _int_at_least(cfg, "algo.learning_starts", 0)
    _int_at_least(cfg, "algo.greedy_every", 0)
    _int_at_least(cfg, "algo.n_step", 1)
    _in_range(cfg, "algo.adam_eps", 0, math.inf, lo_open=True, hi_open=True)
    _in_range(cfg, "algo.action_gap", 0, 1)
    _in_range(cfg, "algo.lr_anneal", 0, 1)
    _in_range(cfg, "algo.eval_ema", 0, 1)
    _int_at_least(cfg, "algo.seq_len", 1)
    _int_at_least(cfg, "algo.burn_in", 0)
    if cfg.algo.recurrent:
        window = cfg.algo.burn_in + cfg.algo.seq_len + cfg.algo.n_step - 1
        for key in ("learning_starts", "buffer_size"):
            if cfg.algo[key] < window:
                raise ConfigError(
                    f"algo.{key} = {cfg.algo[key]}: a recurrent learner needs >= one replayed "
                    f"window of algo.burn_in + algo.seq_len + algo.n_step - 1 = {window} rows"
                )
    if cfg.algo.batch_size > cfg.algo.buffer_size:
        raise ConfigError(
            f"algo.batch_size = {cfg.algo.batch_size}: must be <= algo.buffer_size = "
            f"{cfg.algo.buffer_size}"
        )
    hidden = cfg_value(cfg, "algo.hidden")
    if not hidden or not all(_is_int(h) and h >= 1 for h in hidden):
        raise ConfigError(f"algo.hidden = {hidden!r}: must be a non-empty list of integers >= 1")
    _choice(cfg, "algo.loss", ("mse", "huber"))


def _check_train_env(cfg: Any) -> None:
    for key in ("total_steps", "eval_every", "checkpoint_every", "torch_threads"):
        _int_at_least(cfg, f"train.{key}", 1)
    _int_at_least(cfg, "train.eval_episodes", 0)
    _in_range(cfg, "train.log_every_s", 0, math.inf, lo_open=True, hi_open=True)
    device = str(cfg.train.device)
    if device != "cpu" and not device.startswith("cuda"):
        raise ConfigError(f"train.device = {device!r}: must be cpu, cuda or cuda:N")
    for key in ("n_agents", "max_steps", "sensor_range"):
        _int_at_least(cfg, f"env.{key}", 1)
    if cfg.env.request_queue_size is not None:
        _int_at_least(cfg, "env.request_queue_size", 1)
    _choice(cfg, "env.reward_type", ("individual", "global", "two_stage"))
    _choice(cfg, "env.time_limit", ("truncate", "done"))


def validate_run_config(cfg: Any) -> None:
    """Refuse a composed run config with a value out of range (one line naming the key)."""
    _schema_keys(cfg)
    if not _is_int(cfg.seed) or cfg.seed < 0:
        raise ConfigError(f"seed = {cfg.seed!r}: must be an integer >= 0")
    for key in ("name", "run"):
        v = str(cfg_value(cfg, key))
        if not v or v in (".", "..") or "/" in v or "\\" in v:
            raise ConfigError(f"{key} = {v!r}: must be a non-empty directory name (no '/')")
    _int_at_least(cfg, "sweep.pack_size", 1)
    _check_algo(cfg)
    _check_train_env(cfg)


def config_warnings(cfg: Any) -> list[str]:
    """Valid but probably unintended settings, one line each."""
    out = []
    if cfg.algo.learning_starts >= cfg.train.total_steps:
        out.append(
            f"algo.learning_starts = {cfg.algo.learning_starts} >= train.total_steps = "
            f"{cfg.train.total_steps}: no update happens, nothing will be learnt"
        )
    return out


# ---- comparing a run's config with the one on disk -----------------------------------------------


def is_volatile(key: str, extra: tuple[str, ...] = ()) -> bool:
    """Whether a dotted key is (under) one of `VOLATILE_KEYS` or `extra`."""
    return any(key == k or key.startswith(k + ".") for k in (*VOLATILE_KEYS, *extra))


def flatten(tree: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(tree, dict):
        out: dict[str, Any] = {}
        for k, v in tree.items():
            out.update(flatten(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: tree}


def schema_tree() -> dict[str, dict[str, Any]]:
    """Every schema group's defaults as plain containers (MISSING values as "???")."""
    from omegaconf import OmegaConf

    from warehouse_marl.rewards.config import RewardConfig

    groups = {"algo": AlgoConfig, "env": EnvConfig, "train": TrainConfig, "reward": RewardConfig}
    return {g: OmegaConf.to_container(OmegaConf.structured(s)) for g, s in groups.items()}


def schema_defaults() -> dict[str, Any]:
    return flatten(schema_tree())


def upgrade_config(cfg: Any) -> Any:
    """A config written by an older version in today's terms: keys renamed (`LEGACY_KEYS`), and
    the `algo`, `env` and `train` keys added to the schema since filled with their defaults
    (which keep the old behaviour: every option is added off)."""
    from omegaconf import MISSING, OmegaConf

    c = OmegaConf.to_container(cfg, resolve=False)
    for old, new in LEGACY_KEYS.items():
        (og, ok), (ng, nk) = old.split(".", 1), new.split(".", 1)
        if ok in c.get(og, {}) and nk not in c.get(ng, {}):
            c[ng][nk] = c[og].pop(ok)
    defaults = schema_tree()
    for group in ("algo", "env", "train"):
        if not isinstance(c.get(group), dict):
            continue
        for key, default in defaults[group].items():
            if key not in c[group] and default != MISSING:
                c[group][key] = default
    return OmegaConf.create(c)


def load_run_config(path: Any) -> Any:
    """A run directory's config.yaml (never rewritten), with today's key names."""
    from omegaconf import OmegaConf

    return upgrade_config(OmegaConf.load(path))


def config_diff(old: Any, new: Any, ignore: tuple[str, ...] = ()) -> list[str]:
    """`key: old -> new` for every value that differs, except volatile keys and `ignore`.

    A key the old config lacks counts as equal when the new value is its schema default (a key
    added to the schema later, whose default keeps the old behaviour).
    """
    from omegaconf import OmegaConf

    def flat(c: Any) -> dict[str, Any]:
        c = OmegaConf.to_container(upgrade_config(c), resolve=True)
        return {k: v for k, v in flatten(c).items() if not is_volatile(k, ignore)}

    a, b = flat(old), flat(new)
    defaults = schema_defaults()
    out = []
    for k in sorted(set(a) | set(b)):
        if k not in a and k in defaults and defaults[k] == b[k]:
            continue
        if a.get(k, "<absent>") != b.get(k, "<absent>"):
            out.append(f"{k}: {a.get(k, '<absent>')} -> {b.get(k, '<absent>')}")
    return out


# ---- composing -----------------------------------------------------------------------------------


def compose_config(overrides: list[str] | None = None):
    """The run config `wmarl train <overrides>` would use, composed outside a Hydra app
    (benchmarks, scripts, tests and `wmarl sweep`'s planning step)."""
    from hydra import initialize_config_module

    register_configs()
    with initialize_config_module("warehouse_marl.conf", version_base="1.3"):
        return compose_checked(list(overrides or []))


def compose_checked(overrides: list[str]):
    """Hydra's `compose` of the run config inside an initialised Hydra, then
    `check_bool_overrides` (the one composition `compose_config` and the Hydra app share)."""
    from hydra import compose

    cfg = compose(config_name="config", overrides=overrides)
    check_bool_overrides(overrides, cfg)
    return cfg


def check_bool_overrides(overrides: list[str], cfg: Any) -> None:
    """Refuse an override that sets a bool key to anything but true / false: OmegaConf takes any
    integer (`env.obs_requests=2` would be true) and "yes" / "on" without a word."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import BooleanNode, DictConfig, OmegaConf

    for o in OverridesParser.create().parse_overrides(overrides):
        if o.is_sweep_override() or o.is_delete() or o.value() is None:
            continue
        key = o.key_or_group
        parent_key, _, leaf = key.rpartition(".")
        parent = OmegaConf.select(cfg, parent_key) if parent_key else cfg
        if not isinstance(parent, DictConfig) or leaf not in parent:
            continue
        if isinstance(parent._get_node(leaf), BooleanNode) and not isinstance(o.value(), bool):
            raise ConfigError(f"{key} = {o.get_value_element_as_str()}: must be true or false")


def register_configs() -> None:
    """Put the schemas in Hydra's ConfigStore (idempotent), outside the selectable groups: the
    group files extend `<group>_schema`, so `algo=...` lists only real presets."""
    from hydra.core.config_store import ConfigStore

    from warehouse_marl.rewards.config import register_configs as register_reward

    cs = ConfigStore.instance()
    cs.store(name="base_config", node=RunConfig)
    cs.store(name="algo_schema", node=AlgoConfig)
    cs.store(name="env_schema", node=EnvConfig)
    cs.store(name="train_schema", node=TrainConfig)
    register_reward(cs)
