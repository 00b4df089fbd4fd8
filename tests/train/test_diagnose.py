"""`wmarl diagnose`: its loop detector, its agreement with the behaviour report, its one-line
errors. Plays a committed policy (results/rware-tiny-2ag-2m, 2 robots) for a few episodes."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import torch

from warehouse_marl.train import diagnose

RUN = Path(__file__).resolve().parents[2] / "results/rware-tiny-2ag-2m/dqn_plus-sparse-s3"


class _Noop:
    """A learner whose Q-values always prefer NOOP: the joint state never changes."""

    def __init__(self, learner) -> None:  # noqa: ANN001 - the policy's learner
        self.learner = learner

    def q_values(self, obs: np.ndarray) -> torch.Tensor:
        q = torch.zeros(obs.shape[0], obs.shape[1], len(diagnose.ACTIONS))
        q[..., diagnose.ACTIONS.index("NOOP")] = 1.0
        return q

    def end_episodes(self, done: np.ndarray) -> None:
        self.learner.end_episodes(done)


def test_a_standstill_is_a_loop_of_period_1_closed_at_step_1(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    real = diagnose.load

    def noop_load(run_dir: Path, online: bool = False):  # noqa: ANN202
        pol, env, learner = real(run_dir, online)
        return pol, env, _Noop(learner)

    monkeypatch.setattr(diagnose, "load", noop_load)
    eps = diagnose.loops([RUN], episodes=2, seed=7)
    max_steps = int(diagnose.load(RUN)[0].cfg.env.max_steps)
    assert eps == [(0, 1, 1, max_steps)] * 2  # 0 deliveries, loop at step 1, period 1, stalled


def test_loops_and_the_behaviour_report_play_the_same_greedy_episodes(
    capsys: pytest.CaptureFixture[str],
) -> None:
    eps = diagnose.loops([RUN], episodes=2, seed=5)
    assert diagnose.main([str(RUN), "--episodes", "2", "--seed", "5"]) == 0
    per_robot = [
        float(x) for x in re.findall(r"deliveries/episode ([0-9.]+)", capsys.readouterr().out)
    ]
    assert len(per_robot) == 2  # two robots
    assert sum(per_robot) * 2 == pytest.approx(sum(e[0] for e in eps), abs=0.011)
    assert sum(e[0] for e in eps) > 0  # a trained policy delivers: the comparison means something


def test_the_loops_summary_counts_every_episode(capsys: pytest.CaptureFixture[str]) -> None:
    assert diagnose.main([str(RUN), "--loops", "--episodes", "3"]) == 0
    out = capsys.readouterr().out.splitlines()
    per_episode = out[0].split(": ", 1)[1].split(", ")
    assert len(per_episode) == 3 and all(re.fullmatch(r"\d+L?", e) for e in per_episode)
    looped = sum(e.endswith("L") for e in per_episode)
    assert out[1].startswith(f"3 greedy episodes (L: an exact loop): {looped} loop")


@pytest.mark.parametrize(
    "argv",
    [
        [str(RUN), "--loops", "--temperature", "0.01"],
        [str(RUN), "--loops", "--epsilon", "0.1"],
        [str(RUN), "--mean-of", "2"],
        [str(RUN), "--episodes", "0"],
        [str(RUN), str(RUN)],
        ["/nonexistent/run"],
    ],
)
def test_bad_arguments_get_one_line_and_exit_2(
    argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert diagnose.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("wmarl diagnose: error:"), err
