"""The packed IQL training loop: R independent runs stepped together, read top to bottom.

Each run is one env of a vectorised `VecWarehouse`, N Q-networks (one per robot) among the pack's
K = R * N stacked networks, its own reward model state, its own slice of the pack's replay array,
and its own RNG streams (env, exploration, replay sampling, evaluation), all derived from its seed.
Nothing a run computes reads another run's numbers, so a run's results do not depend on its pack
(tests/train/test_pack.py trains a run alone and in a pack and compares).

Per step (CleanRL's dqn.py, vectorised over runs):
    a_t   = epsilon-greedy(Q(o_t))                         per run, per robot
    o_t+1, r_t, events = sim.step(a_t)
    r_t   = reward_model(events)                           shaped reward (and the task reward)
    D    <- (o_t, a_t, r_t, o_t+1, terminated_t)           truncation still bootstraps
    every train_freq steps: minimise eq. 5 with target eq. 7 (DQN) or eq. 8 (Double DQN)
    every target_update steps: theta^- <- theta
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from warehouse_marl.agents import BatchedDQN, BatchedReplay, linear_epsilon
from warehouse_marl.rewards import make_reward_model
from warehouse_marl.sim import VecWarehouse, get_layout
from warehouse_marl.train.results import (
    EPISODE_COLUMNS,
    EVAL_COLUMNS,
    CsvLog,
    ResultsError,
    atomic_torch_save,
    atomic_write_json,
    atomic_write_text,
    check_writable,
)

# config keys every run of a pack must share: they define the one simulator, the stacked network
# shape and the lockstep schedule of updates
PACK_KEYS = (
    "env",
    "algo.hidden",
    "algo.batch_size",
    "algo.buffer_size",
    "algo.learning_starts",
    "algo.train_freq",
    "algo.target_update",
    "algo.tau",
    "algo.loss",
    "algo.share_params",
    "algo.n_step",
    "algo.dueling",
    "algo.layer_norm",
    "algo.agent_id",
    "algo.normalize_obs",
    "algo.adam_eps",
    "train.total_steps",
    "train.eval_every",
    "train.eval_episodes",
    "train.checkpoint_every",
    "train.device",
)
# keys that may change between a run and its resumption without changing its numbers
VOLATILE_KEYS = ("train.progress", "pack", "resume", "sweep", "train.torch_threads")


@dataclasses.dataclass
class RunSpec:
    cfg: DictConfig
    run_dir: Path


def _get(cfg: DictConfig, dotted: str) -> Any:
    v = OmegaConf.select(cfg, dotted)
    return OmegaConf.to_container(v, resolve=True) if OmegaConf.is_config(v) else v


def _comparable(cfg: DictConfig) -> dict:
    c = OmegaConf.to_container(cfg, resolve=True)
    for k in VOLATILE_KEYS:
        head, _, tail = k.partition(".")
        if tail:
            c.get(head, {}).pop(tail, None)
        else:
            c.pop(head, None)
    return c


def check_pack(cfgs: list[DictConfig]) -> None:
    """Refuse a pack whose runs cannot share one simulator and one stacked learner."""
    first = cfgs[0]
    for c in cfgs[1:]:
        bad = [k for k in PACK_KEYS if _get(c, k) != _get(first, k)]
        if bad:
            raise ValueError(
                f"runs {first.run!r} and {c.run!r} cannot be packed: they differ in "
                f"{', '.join(bad)} (a pack shares one layout, network shape and schedule)"
            )
    runs = [c.run for c in cfgs]
    if len(set(runs)) != len(runs):
        raise ValueError(f"a pack has two runs with the same name: {runs}")


def _seeds(seed: int, n: int) -> list[int]:
    return [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(n)]


@dataclasses.dataclass
class _Run:
    """The per-run bookkeeping the loop needs (everything else lives in stacked arrays)."""

    spec: RunSpec
    r: int  # row in the pack
    episodes_csv: CsvLog
    eval_csv: CsvLog
    act_rng: np.random.Generator
    replay_rng: np.random.Generator
    env_seed: int
    eval_seed: int
    episode: int = 0
    wall_s: float = 0.0


def _start_step(spec: RunSpec) -> tuple[int, dict | None]:
    """Where a run starts: 0, its checkpoint's step, or -1 when it already finished."""
    ckpt_path = spec.run_dir / "checkpoints" / "last.pt"
    cfg_path = spec.run_dir / "config.yaml"
    if not cfg_path.exists():
        return 0, None
    old = OmegaConf.load(cfg_path)
    if _comparable(old) != _comparable(spec.cfg):
        raise ResultsError(
            f"{spec.run_dir} holds a run with a different config; use another name="
            " (results/<name>) or remove that directory"
        )
    if not spec.cfg.resume:
        raise ResultsError(
            f"{spec.run_dir} exists and resume=false: remove it or use another name="
        )
    if not ckpt_path.exists():
        return 0, None
    try:
        ckpt = torch.load(ckpt_path, map_location="cpu", weights_only=False)
        step = int(ckpt["step"])
    except Exception as e:  # any unreadable checkpoint is a user-facing error, not a traceback
        raise ResultsError(
            f"checkpoint {ckpt_path} is corrupt ({type(e).__name__}); delete it to restart the run"
        ) from None
    if step >= int(spec.cfg.train.total_steps) and ckpt.get("done"):
        return -1, ckpt
    return step, ckpt


def train_pack(
    specs: list[RunSpec], progress: bool | None = None, on_step: Callable[[int], None] | None = None
) -> list[dict]:
    """Train every run of `specs` (one pack) to its end, resuming where checkpoints exist.

    `on_step(step)` is called after every env step (benchmarks time the loop with it).
    """
    if not specs:
        return []
    for s in specs:
        if int(s.cfg.train.total_steps) <= 0:
            raise ValueError(f"train.total_steps must be > 0, got {s.cfg.train.total_steps}")
    check_pack([s.cfg for s in specs])
    starts: dict[int, list[tuple[RunSpec, dict | None]]] = {}
    results = []
    for s in specs:
        check_writable(s.run_dir)
        step, ckpt = _start_step(s)
        if step < 0:
            print(f"wmarl: {s.run_dir} is already done")
            results.append(ckpt["summary"])
            continue
        starts.setdefault(step, []).append((s, ckpt))
    # runs of a pack step in lockstep: runs resuming from different steps train as separate packs
    for group in starts.values():
        results += _train_lockstep(group, progress, on_step)
    return results


def _train_lockstep(
    group: list[tuple[RunSpec, dict | None]], progress: bool | None, on_step
) -> list[dict]:
    specs = [s for s, _ in group]
    cfg0 = specs[0].cfg
    torch.set_num_threads(int(cfg0.train.torch_threads))
    device = torch.device(cfg0.train.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError("train.device=cuda but no CUDA device is available; use train.device=cpu")
    R = len(specs)
    env_cfg = cfg0.env
    N = int(env_cfg.n_agents)
    env = make_sim(env_cfg, R)
    eval_env = make_sim(env_cfg, R)
    T = int(cfg0.train.total_steps)
    a = cfg0.algo
    total_episodes = math.ceil(T / int(env_cfg.max_steps))

    # --- per-run pieces ------------------------------------------------------------------------
    runs: list[_Run] = []
    for r, s in enumerate(specs):
        env_seed, _net_seed, act_seed, replay_seed, eval_seed = _seeds(int(s.cfg.seed), 5)
        runs.append(
            _Run(
                spec=s,
                r=r,
                episodes_csv=CsvLog(s.run_dir / "episodes.csv", EPISODE_COLUMNS),
                eval_csv=CsvLog(s.run_dir / "eval.csv", EVAL_COLUMNS),
                act_rng=np.random.default_rng(act_seed),
                replay_rng=np.random.default_rng(replay_seed),
                env_seed=env_seed,
                eval_seed=eval_seed,
            )
        )

    # reward models: runs with an identical reward config share one batched model over their envs
    groups: dict[str, list[int]] = {}
    for run in runs:
        key = OmegaConf.to_yaml(run.spec.cfg.reward, resolve=True)
        groups.setdefault(key, []).append(run.r)
    reward_groups = [
        (np.array(idx), make_reward_model(specs[idx[0]].cfg.reward, len(idx), N, total_episodes))
        for idx in groups.values()
    ]

    learner = make_learner([s.cfg for s in specs], env, device)
    # observations are small non-negative ints (coordinates, flags): exact in uint8 below 256 cells
    check = max(env.height, env.width) > 255
    replay = BatchedReplay(R, int(a.buffer_size), N, env.obs_dim, check=check, device=device)

    # --- start or resume ------------------------------------------------------------------------
    ckpts = [c for _, c in group]
    start = int(ckpts[0]["step"]) if ckpts[0] is not None else 0
    obs = env.reset(seed=[run.env_seed for run in runs])
    ep_shaped = np.zeros((R, N))
    ep_task = np.zeros((R, N))
    ep_deliv = np.zeros((R, N), dtype=np.int64)
    ep_compl = np.zeros((R, N), dtype=np.int64)
    ep_len = np.zeros(R, dtype=np.int64)
    K = learner.K
    loss_sum = np.zeros(K)
    q_sum = np.zeros(K)
    n_upd = np.zeros(R, dtype=np.int64)
    if start > 0:
        for run, ckpt in zip(runs, ckpts, strict=True):
            _restore(run, ckpt, env, learner, replay, reward_groups)
            ep_shaped[run.r], ep_task[run.r] = ckpt["ep_shaped"], ckpt["ep_task"]
            ep_deliv[run.r], ep_compl[run.r] = ckpt["ep_deliv"], ckpt["ep_compl"]
            ep_len[run.r] = ckpt["ep_len"]
            ks = _nets(learner, run.r)
            loss_sum[ks], q_sum[ks], n_upd[run.r] = ckpt["loss_sum"], ckpt["q_sum"], ckpt["n_upd"]
        obs = env.observe()
    for run, ckpt in zip(runs, ckpts, strict=True):
        s = run.spec
        if ckpt is None:
            atomic_write_text(s.run_dir / "config.yaml", OmegaConf.to_yaml(s.cfg, resolve=True))
        run.episodes_csv.open(None if ckpt is None else ckpt["csv_bytes"]["episodes"])
        run.eval_csv.open(None if ckpt is None else ckpt["csv_bytes"]["eval"])
        _write_summary(run, "running", start)

    # --- the loop ---------------------------------------------------------------------------------
    # plain ints: reading OmegaConf nodes inside the loop would cost more than the simulator step
    # one epsilon schedule per run (they may differ within a pack)
    eps_start = np.array([float(s.cfg.algo.eps_start) for s in specs])
    eps_end = np.array([float(s.cfg.algo.eps_end) for s in specs])
    eps_duration = np.array([max(1, int(float(s.cfg.algo.eps_fraction) * T)) for s in specs])
    learning_starts, train_freq = int(a.learning_starts), int(a.train_freq)
    target_update, batch_size = int(a.target_update), int(a.batch_size)
    eval_every, ckpt_every = int(cfg0.train.eval_every), int(cfg0.train.checkpoint_every)
    share = bool(a.share_params)
    n_step = int(a.n_step)
    act_rngs = [run.act_rng for run in runs]
    replay_rngs = [run.replay_rng for run in runs]
    bar = _progress_bar(R * T, R * start, progress, cfg0, R)
    t0 = time.perf_counter()
    last_deliv = np.zeros(R)
    for t in range(start, T):
        eps = linear_epsilon(t, eps_start, eps_end, eps_duration)
        actions = learner.act(obs, eps, act_rngs)
        next_obs, sim_r, terminated, truncated, info = env.step(actions)
        shaped = np.empty((R, N), dtype=np.float32)
        task = np.empty((R, N), dtype=np.float32)
        compl = np.empty((R, N), dtype=np.int64)
        for idx, model in reward_groups:
            out = model(info["events"][idx], sim_r[idx])
            shaped[idx], task[idx], compl[idx] = out.shaped, out.task, out.completions
        # store the true last observation of an ended episode, not the auto-reset one
        replay.add(obs, actions, shaped, info["final_obs"], terminated, info["done"])
        ep_shaped += shaped
        ep_task += task
        ep_deliv += info["deliveries"]
        ep_compl += compl
        ep_len += 1
        obs = next_obs
        step = t + 1

        if step > learning_starts and step % train_freq == 0:
            batch = replay.sample(batch_size, replay_rngs, n_step)
            stats = learner.update(batch)
            loss_sum += stats.loss.cpu().numpy()
            q_sum += stats.q_mean.cpu().numpy()
            n_upd += 1
        if step % target_update == 0:
            learner.sync_target()

        done = info["done"]
        if done.any():
            for idx, model in reward_groups:
                model.reset(done[idx])
            for run in runs:
                if not done[run.r]:
                    continue
                r, ks = run.r, _nets(learner, run.r)
                rows = []
                for i in range(N):
                    k = ks.start + (0 if share else i)
                    has = n_upd[r] > 0
                    rows.append(
                        (
                            step,
                            run.episode,
                            i,
                            float(ep_shaped[r, i]),
                            float(ep_task[r, i]),
                            int(ep_deliv[r, i]),
                            int(ep_compl[r, i]),
                            int(ep_len[r]),
                            float(eps[r]),
                            float(loss_sum[k] / n_upd[r]) if has else None,
                            float(q_sum[k] / n_upd[r]) if has else None,
                        )
                    )
                run.episodes_csv.write_rows(rows)
                run.episode += 1
                last_deliv[r] = ep_deliv[r].sum()
                ep_shaped[r] = ep_task[r] = ep_deliv[r] = ep_compl[r] = ep_len[r] = 0
                loss_sum[ks] = q_sum[ks] = 0.0
                n_upd[r] = 0
            if bar is not None:
                bar.set_postfix(episodes=runs[0].episode, deliveries=f"{last_deliv.mean():.2f}")

        if step % eval_every == 0 or step == T:
            _evaluate(runs, eval_env, learner, reward_groups, cfg0, step, N)
        if step % ckpt_every == 0 or step == T:
            elapsed = time.perf_counter() - t0
            for run in runs:
                run.wall_s += elapsed
            t0 = time.perf_counter()
            for run in runs:
                _checkpoint(
                    run,
                    step,
                    step == T,
                    env,
                    learner,
                    replay,
                    reward_groups,
                    dict(
                        ep_shaped=ep_shaped[run.r].copy(),
                        ep_task=ep_task[run.r].copy(),
                        ep_deliv=ep_deliv[run.r].copy(),
                        ep_compl=ep_compl[run.r].copy(),
                        ep_len=int(ep_len[run.r]),
                        loss_sum=loss_sum[_nets(learner, run.r)].copy(),
                        q_sum=q_sum[_nets(learner, run.r)].copy(),
                        n_upd=int(n_upd[run.r]),
                    ),
                )
        if bar is not None:
            bar.update(R)
        if on_step is not None:
            on_step(step)
    if bar is not None:
        bar.close()
    out = []
    for run in runs:
        run.episodes_csv.close()
        run.eval_csv.close()
        out.append(_summary(run, "done", T))
    return out


def make_sim(env_cfg: DictConfig, n_envs: int, autoreset: bool = True) -> VecWarehouse:
    """The vectorised simulator for an `env` config group (one env per run)."""
    return VecWarehouse(
        get_layout(env_cfg.layout),
        int(env_cfg.n_agents),
        n_envs=n_envs,
        request_queue_size=env_cfg.request_queue_size,
        max_steps=int(env_cfg.max_steps),
        sensor_range=int(env_cfg.sensor_range),
        reward_type=env_cfg.sim_reward,
        time_limit=env_cfg.time_limit,
        autoreset=autoreset,
    )


def make_learner(cfgs: list[DictConfig], env: VecWarehouse, device: torch.device) -> BatchedDQN:
    """The pack's stacked learner: network seeds from each run's seed, per-run gamma and flag."""
    a = cfgs[0].algo
    return BatchedDQN(
        len(cfgs),
        env.n_agents,
        env.obs_dim,
        env.n_actions,
        seeds=[_seeds(int(c.seed), 5)[1] for c in cfgs],
        hidden=list(a.hidden),
        lr=[float(c.algo.lr) for c in cfgs],
        gamma=[float(c.algo.gamma) for c in cfgs],
        double=[bool(c.algo.double) for c in cfgs],
        loss=str(a.loss),
        max_grad_norm=[float(c.algo.max_grad_norm) for c in cfgs],
        tau=float(a.tau),
        share_params=bool(a.share_params),
        agent_id=bool(a.agent_id),
        dueling=bool(a.dueling),
        layer_norm=bool(a.layer_norm),
        adam_eps=float(a.adam_eps),
        input_scale=obs_scale(env) if a.normalize_obs else None,
        device=device,
    )


def obs_scale(env: VecWarehouse) -> np.ndarray:
    """Per-feature input scale putting RWARE's absolute x, y (features 0, 1) in [0, 1]; every
    other feature is a 0/1 flag."""
    scale = np.ones(env.obs_dim, np.float32)
    scale[0], scale[1] = 1.0 / max(1, env.width - 1), 1.0 / max(1, env.height - 1)
    return scale


def _nets(learner: BatchedDQN, r: int) -> slice:
    """Rows of run r's networks in the stacked buffers."""
    n = learner.nets_per_run
    return slice(r * n, (r + 1) * n)


def _progress_bar(total: int, initial: int, progress: bool | None, cfg: DictConfig, R: int):
    from tqdm import tqdm

    show = cfg.train.progress if progress is None else progress
    if not show:
        return None
    # disable=None: tqdm stays quiet when stderr is not a TTY (CI logs, launcher jobs)
    return tqdm(
        total=total,
        initial=initial,
        unit="step",
        unit_scale=True,
        desc=f"{cfg.name}: {R} run(s)",
        disable=None,
        smoothing=0.05,
    )


def _group_of(r: int, reward_groups) -> tuple[Any, int]:
    for idx, model in reward_groups:
        hit = np.nonzero(idx == r)[0]
        if hit.size:
            return model, int(hit[0])
    raise KeyError(r)


def _evaluate(runs, eval_env, learner, reward_groups, cfg, step, N) -> None:
    """Greedy episodes on a separate simulator, seeded per run and per evaluation point."""
    n_ep = int(cfg.train.eval_episodes)
    if n_ep <= 0:
        return
    R = len(runs)
    obs = eval_env.reset(seed=[_seeds(run.eval_seed + step, 1)[0] for run in runs])
    models = [(idx, copy.deepcopy(m)) for idx, m in reward_groups]
    for idx, m in models:
        m.reset(np.ones(len(idx), dtype=bool), count_episode=False)  # price with training's m
    task = np.zeros((R, N))
    shaped = np.zeros((R, N))
    deliv = np.zeros((R, N))
    finished = np.zeros(R, dtype=np.int64)
    while (finished < n_ep).any():
        actions = learner.act(obs)
        obs, sim_r, _, _, info = eval_env.step(actions)
        live = (finished < n_ep)[:, None]
        for idx, m in models:
            o = m(info["events"][idx], sim_r[idx])
            shaped[idx] += o.shaped * live[idx]
            task[idx] += o.task * live[idx]
        deliv += info["deliveries"] * live
        if info["done"].any():
            for idx, m in models:
                m.reset(info["done"][idx])
            finished += info["done"]
    for run in runs:
        r = run.r
        run.eval_csv.write_rows(
            [
                (step, i, task[r, i] / n_ep, shaped[r, i] / n_ep, deliv[r, i] / n_ep, n_ep)
                for i in range(N)
            ]
        )


def _summary(run: _Run, status: str, step: int) -> dict:
    return {
        "status": status,
        "run": run.spec.cfg.run,
        "step": step,
        "episodes": run.episode,
        "wall_s": round(run.wall_s, 3),
        "total_steps": int(run.spec.cfg.train.total_steps),
    }


def _write_summary(run: _Run, status: str, step: int) -> dict:
    s = _summary(run, status, step)
    atomic_write_json(run.spec.run_dir / "summary.json", s)
    return s


def _checkpoint(run, step, done, env, learner, replay, reward_groups, counters) -> None:
    model, j = _group_of(run.r, reward_groups)
    summary = _summary(run, "done" if done else "running", step)
    state = {
        "step": step,
        "done": done,
        "episode": run.episode,
        "wall_s": run.wall_s,
        "learner": learner.state_dict(runs=[run.r]),
        "replay": replay.state_dict(runs=[run.r]),
        "reward": model.env_state_dict(j),
        "env": env.state_dict(run.r),
        "env_rng": env.get_rng_state()[run.r],
        "act_rng": run.act_rng.bit_generator.state,
        "replay_rng": run.replay_rng.bit_generator.state,
        "csv_bytes": {"episodes": run.episodes_csv.tell(), "eval": run.eval_csv.tell()},
        "summary": summary,
        **counters,
    }
    atomic_torch_save(run.spec.run_dir / "checkpoints" / "last.pt", state)
    atomic_write_json(run.spec.run_dir / "summary.json", summary)


def _restore(run, ckpt, env, learner, replay, reward_groups) -> None:
    model, j = _group_of(run.r, reward_groups)
    try:
        learner.load_state_dict(ckpt["learner"], runs=[run.r])
        replay.load_state_dict(ckpt["replay"], runs=[run.r])
        model.load_env_state_dict(j, ckpt["reward"])
        env.load_state_dict(ckpt["env"], run.r)
        rng_state = env.get_rng_state()
        rng_state[run.r] = ckpt["env_rng"]
        env.set_rng_state(rng_state)
        run.act_rng.bit_generator.state = ckpt["act_rng"]
        run.replay_rng.bit_generator.state = ckpt["replay_rng"]
        run.episode = int(ckpt["episode"])
        run.wall_s = float(ckpt["wall_s"])
    except (KeyError, ValueError, RuntimeError, TypeError) as e:
        raise ResultsError(
            f"checkpoint of {run.spec.run_dir} does not fit this run ({type(e).__name__}: {e});"
            " delete checkpoints/last.pt to restart it"
        ) from None
