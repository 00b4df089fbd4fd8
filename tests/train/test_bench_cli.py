"""The benchmark commands run and print their tables (numbers are not asserted: no timed tests)."""


def test_bench_env_prints_the_ratio_table(run_cli):
    p = run_cli(
        "bench",
        "env",
        "--layouts",
        "tiny",
        "--steps",
        "400",
        "--batch-sizes",
        "1,4",
        "--repeats",
        "1",
    )
    assert p.returncode == 0, p.stderr
    assert "rware 2.0.0" in p.stdout and "x rware" in p.stdout
    assert p.stdout.count("| tiny |") == 3


def test_bench_train_prints_reference_and_packs(run_cli):
    p = run_cli(
        "bench",
        "train",
        "--steps",
        "60",
        "--warmup",
        "20",
        "--repeats",
        "1",
        "--packs",
        "1,2",
        "--no-rware",
        "--jobs",
        "2",
        "env=paper-compact",
        "algo.batch_size=8",
    )
    assert p.returncode == 0, p.stderr
    assert "reference (CleanRL-style loop, our sim)" in p.stdout
    assert "wmarl pack of 2" in p.stdout and "projected paper grid" in p.stdout
    # --jobs: the packs timed again, two processes at once, and the grid projected at that rate
    assert "| wmarl 2 packs of 1 at once |" in p.stdout
    assert "| wmarl 2 packs of 2 at once |" in p.stdout
    assert "with 2 packs at once (--jobs 2)" in p.stdout


def test_bench_train_refuses_jobs_below_one(run_cli):
    p = run_cli("bench", "train", "--jobs", "0")
    assert p.returncode == 2 and "--jobs must be >= 1, got 0" in p.stderr


def test_bench_without_a_target_is_a_usage_error(run_cli):
    p = run_cli("bench")
    assert p.returncode == 2 and "usage" in p.stderr


def test_bench_train_ab_interleaves_the_configs_and_prints_ratios_to_the_base(run_cli):
    common = ["--packs", "2", "--steps", "40", "--warmup", "20", "--rounds", "2"]
    p = run_cli(
        "bench", "train", "--ab", "algo.hidden=[32,32]", *common, "env=paper-compact",
        "algo.batch_size=8",
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    order = [ln.split(": ")[1] for ln in p.stdout.splitlines() if ln.startswith("round ")]
    assert order == ["config 0", "config 1", "config 1", "config 0"]  # rotated each round
    base = next(ln for ln in p.stdout.splitlines() if ln.startswith("| base: "))
    assert "env=paper-compact algo.batch_size=8" in base and base.endswith("| 1.00 | 1.00 |")
    assert any(ln.startswith("| algo.hidden=[32,32] | ") for ln in p.stdout.splitlines())
    assert "reference (CleanRL-style loop" not in p.stdout  # an A/B times the configs only


def test_bench_train_ab_refuses_a_bad_variant_before_timing(run_cli):
    p = run_cli("bench", "train", "--ab", "algo.nonsense=3", "--no-rware")
    assert p.returncode == 2
    assert "algo.nonsense" in p.stderr and "Traceback" not in p.stderr
    assert "round " not in p.stdout
