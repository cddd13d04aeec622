"""The experiments' confidence intervals (Wilson, bootstrap over trials), the teach spread over seeds, --seeds."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from eventlog.experiments.intervals import bootstrap_mean, wilson
from eventlog.experiments.teach_spread import spread
from schemas import Header
from schemas.teach import GraspError, TeachEvaluation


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


def _evaluation(seed: int, errors: list[tuple[float, float | None]]) -> TeachEvaluation:
    rows = []
    for trial, (base, var) in enumerate(errors):
        rows.append(GraspError(trial=trial, source="baseline", found=True, error_cm=base, z_error_mm=1.0))
        rows.append(GraspError(trial=trial, source="var", found=var is not None, error_cm=var or 0.0,
                               z_error_mm=-2.0, theta_error_rad=-0.1))
    return TeachEvaluation(header=Header(0, 0), buttons=[1], trials=len(errors), seed=seed,
                           test_trials=list(range(len(errors))), rows=rows, summaries=[])


def test_the_teach_spread_pools_test_trials_over_seeds_beside_the_papers() -> None:
    runs = [_evaluation(0, [(8.0, 2.0), (10.0, 11.0)]), _evaluation(1, [(6.0, None), (12.0, 3.0)])]
    summary = spread(runs, buttons=1)
    sim = summary["simulation"]
    assert sim["baseline_cm"]["mean"] == pytest.approx(9.0) and sim["baseline_cm"]["n"] == 4
    assert sim["baseline_cm"]["std"] == pytest.approx(np.std([8.0, 10.0, 6.0, 12.0]))
    assert (sim["baseline_cm"]["min"], sim["baseline_cm"]["max"]) == (6.0, 12.0)
    assert sim["var_cm"]["n"] == 3 and sim["var_z_mm"]["mean"] == pytest.approx(2.0)  # magnitudes
    assert sim["var_theta_rad"]["mean"] == pytest.approx(0.1)
    assert (sim["var_worse"]["k"], sim["var_worse"]["n"]) == (1, 3)
    assert (sim["var_not_found"]["k"], sim["var_not_found"]["n"]) == (1, 4)
    assert summary["seed_means"]["baseline_cm"] == [9.0, 9.0]
    assert summary["seed_means"]["var_cm"] == [6.5, 3.0]
    paper = summary["paper"]
    assert paper["baseline_cm"]["mean"] == pytest.approx(8.426) and paper["var_cm"]["n"] == 9
    assert (paper["var_worse"]["k"], paper["var_worse"]["n"]) == (2, 9)
    assert summary["paper_stated"]["var_cm"] == 4.53
