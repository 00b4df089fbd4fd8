"""User mistakes get one clear line and a non-zero exit, never a traceback or half a file."""

import torch


def _no_traceback(p):
    assert "Traceback" not in p.stderr, p.stderr


def test_unknown_group_option(run_cli, tmp_path):
    p = run_cli("train", "algo=dqnn", f"results_dir={tmp_path}")
    assert p.returncode != 0
    assert "dqnn" in p.stderr and "algo" in p.stderr
    _no_traceback(p)


def test_typo_key_is_refused_by_the_schema(run_cli, tmp_path):
    p = run_cli("train", "algo.learning_rate=0.1", f"results_dir={tmp_path}")
    assert p.returncode != 0
    assert "learning_rate" in p.stderr
    _no_traceback(p)


def test_negative_steps(run_cli, tmp_path, small_overrides):
    p = run_cli("train", *small_overrides, "train.total_steps=-5", f"results_dir={tmp_path}")
    assert p.returncode == 2
    assert "total_steps" in p.stderr
    _no_traceback(p)
    assert not list(tmp_path.rglob("episodes.csv"))


def test_unwritable_results_dir(run_cli, tmp_path, small_overrides):
    blocker = tmp_path / "file"
    blocker.write_text("")
    p = run_cli("train", *small_overrides, f"results_dir={blocker}")
    assert p.returncode == 2
    assert "not writable" in p.stderr
    _no_traceback(p)


def test_corrupt_checkpoint(run_cli, tmp_path, small_overrides):
    args = ["train", *small_overrides, f"results_dir={tmp_path}", "train.total_steps=800"]
    assert run_cli(*args).returncode == 0
    ckpt = next(tmp_path.rglob("last.pt"))
    state = torch.load(ckpt, weights_only=False)
    state["done"] = False
    state["step"] = 400
    torch.save(state, ckpt)
    ckpt.write_bytes(ckpt.read_bytes()[:1000])  # truncated: unreadable
    summary = ckpt.parent.parent / "summary.json"  # a killed run: not done (a done one is kept)
    summary.write_text(summary.read_text().replace('"done"', '"running"'))
    p = run_cli(*args)
    assert p.returncode == 2
    assert "corrupt" in p.stderr and "last.pt" in p.stderr
    _no_traceback(p)


def test_changed_config_does_not_resume_someone_elses_run(run_cli, tmp_path, small_overrides):
    args = ["train", *small_overrides, f"results_dir={tmp_path}", "train.total_steps=300"]
    assert run_cli(*args).returncode == 0
    p = run_cli(*args, "reward.lam=0.5")
    assert p.returncode == 2
    assert "different config" in p.stderr
    _no_traceback(p)


def test_train_help_lists_the_config_groups(run_cli):
    p = run_cli("train", "--help")
    assert p.returncode == 0
    for group in ("algo", "reward", "env", "train"):
        assert group in p.stdout
    assert "ddqn" in p.stdout and "dual" in p.stdout
