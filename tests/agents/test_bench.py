"""The micro-benchmarks run and return milliseconds."""

from warehouse_marl.bench.update import bench_baseline_update, bench_update


def test_bench_functions_run() -> None:
    assert bench_update(2, batch=8, steps=3, warmup=1, replay_rows=16) > 0
    assert bench_update(2, 8, 3, warmup=1, double=False, include_sample=True, replay_rows=16) > 0
    assert bench_update(4, 8, 3, warmup=1, n_agents=2, replay_rows=16) > 0
    assert bench_baseline_update(2, batch=8, steps=2, warmup=1) > 0
