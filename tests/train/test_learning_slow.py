"""On demand (`make test-slow`, a few minutes): IQL actually learns the task, end to end."""

from pathlib import Path

import pandas as pd
import pytest

from warehouse_marl.train.loop import RunSpec, train_pack


@pytest.mark.slow
def test_iql_learns_to_deliver_in_the_compact_layout(cfg_factory):
    cfg = cfg_factory(
        "algo=dqn", "reward=sparse", "seed=11", "env.max_steps=500", "train.total_steps=150000",
        "train.eval_every=50000", "train.checkpoint_every=50000", "algo.learning_starts=10000",
        "algo.train_freq=10", "algo.target_update=1000", "algo.buffer_size=100000",
        "algo.batch_size=32", "algo.hidden=[64,64]",
    )
    train_pack([RunSpec(cfg, Path(cfg.results_dir) / cfg.name / cfg.run)])
    df = pd.read_csv(Path(cfg.results_dir) / cfg.name / cfg.run / "episodes.csv")
    per_ep = df.groupby("episode")["deliveries"].sum()
    first, last = per_ep.iloc[:20].mean(), per_ep.iloc[-20:].mean()
    # a random team delivers ~0.1 per episode here; the learnt one must do clearly better
    assert last > max(1.0, 3 * first), (first, last)
