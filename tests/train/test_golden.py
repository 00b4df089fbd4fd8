"""Refactors keep numbers: two fixed runs reproduce the committed CSVs byte for byte.

The files in tests/train/golden/ were written by scripts/make_golden.py; a change meant to alter
results regenerates them with that script and says so in its commit.
"""

from __future__ import annotations

from pathlib import Path

from warehouse_marl.config import compose_config

GOLDEN_DIR = Path(__file__).parent / "golden"

# paper layout, learning, target syncs, eval and checkpoints inside 3000 steps; DQN/sparse and
# DDQN/dual trained as one pack (the reward models and both targets are exercised)
OVERRIDES = [
    "env=paper",
    "env.max_steps=250",
    "train.total_steps=3000",
    "train.eval_every=1500",
    "train.eval_episodes=1",
    "train.checkpoint_every=1000",
    "train.progress=false",
    "algo.learning_starts=500",
    "algo.train_freq=4",
    "algo.target_update=250",
    "algo.buffer_size=2000",
    "algo.batch_size=16",
    "algo.eps_fraction=0.5",
]
RUNS = (("algo=dqn", "reward=sparse", "seed=11"), ("algo=ddqn", "reward=dual", "seed=12"))


def train_golden(tmp: Path) -> dict[str, dict[str, str]]:
    from warehouse_marl.train.loop import RunSpec, train_pack

    cfgs = [compose_config([*OVERRIDES, f"results_dir={tmp}", "name=g", *r]) for r in RUNS]
    specs = [RunSpec(c, Path(c.results_dir) / c.name / c.run) for c in cfgs]
    train_pack(specs)
    return {
        s.cfg.run: {f: (s.run_dir / f).read_text() for f in ("episodes.csv", "eval.csv")}
        for s in specs
    }


def test_fixed_runs_reproduce_the_golden_csvs_byte_for_byte(tmp_path):
    out = train_golden(tmp_path)
    assert len(out) == len(RUNS)
    for run, files in out.items():
        for name, text in files.items():
            golden = (GOLDEN_DIR / f"{run}.{name}").read_text()
            assert len(text.splitlines()) > 2, (run, name)  # episodes/evals were written
            assert text == golden, f"{run}/{name} differs from tests/train/golden"
