"""The experiments' confidence intervals: Wilson score intervals and the bootstrap over trials."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from eventlog.experiments.intervals import bootstrap_mean, wilson


@pytest.mark.parametrize("k, n", [(0, 8), (5, 8), (8, 8), (78, 100), (1, 1)])
def test_wilson_matches_scipy(k: int, n: int) -> None:
    expected = stats.binomtest(k, n).proportion_ci(0.95, method="wilson")
    got = wilson(k, n)
    assert got is not None
    assert got.value == pytest.approx(k / n)
    assert (got.low, got.high) == pytest.approx((expected.low, expected.high), abs=1e-12)


def test_wilson_refuses_impossible_counts_and_has_no_rate_without_trials() -> None:
    assert wilson(0, 0) is None
    for k, n in ((3, 2), (-1, 4)):
        with pytest.raises(ValueError, match="0 <= successes <= trials"):
            wilson(k, n)


def test_bootstrap_covers_the_mean_and_narrows_with_more_trials() -> None:
    rng = np.random.default_rng(3)
    small, large = rng.normal(7.0, 2.0, 10), rng.normal(7.0, 2.0, 400)
    a, b = bootstrap_mean(small), bootstrap_mean(large)
    assert a is not None and b is not None
    assert a.low < a.value < a.high and a.value == pytest.approx(small.mean())
    assert b.low < 7.0 < b.high
    assert (b.high - b.low) < 0.3 * (a.high - a.low)
    # About 2 * 1.96 * sigma / sqrt(n) wide.
    assert b.high - b.low == pytest.approx(2 * 1.96 * 2.0 / np.sqrt(400), rel=0.2)
    assert bootstrap_mean(small) == a
    assert bootstrap_mean([]) is None
    with pytest.raises(ValueError, match="finite"):
        bootstrap_mean([1.0, float("nan")])


@pytest.mark.parametrize("experiment", ["teach", "laser"])
@pytest.mark.parametrize("seeds", ["0", "-2", "101"])
def test_a_bad_seed_count_is_one_line_before_anything_runs(cli, tmp_path, experiment: str, seeds: str) -> None:
    result = cli("experiment", experiment, "--seeds", seeds, "-o", tmp_path / "out")
    assert result.one_line_error() == f"eventlog: --seeds must be between 1 and 100, not {seeds}"
    assert not (tmp_path / "out").exists()
