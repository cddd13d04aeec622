"""VAR: least squares equals the paper's normal equations; the seeded split is reproducible."""

from __future__ import annotations

import numpy as np
import pytest

from consumers.teach.var import fit_split, fit_var, minimum_trials, predict_var, split_trials


def test_least_squares_equals_the_normal_equation_formula() -> None:
    rng = np.random.default_rng(11)
    y = rng.normal(size=(40, 16)) + np.linspace(1, 3, 16)
    a_true = rng.normal(size=(16, 4))
    x = y @ a_true + 0.01 * rng.normal(size=(40, 4))
    a = fit_var(y, x)
    normal = np.linalg.inv(y.T @ y) @ y.T @ x
    assert np.linalg.cond(y) < 1e3
    assert np.allclose(a, normal, rtol=1e-9, atol=1e-10)
    assert np.allclose(a, a_true, atol=0.02)
    assert np.allclose(predict_var(y, a), y @ normal)


def test_intercept_recovers_an_offset() -> None:
    rng = np.random.default_rng(2)
    y = rng.normal(size=(30, 3))
    x = y @ np.array([[1.0], [2.0], [-1.0]]) + 5.0
    a = fit_var(y, x, intercept=True)
    assert np.allclose(a.ravel(), [1.0, 2.0, -1.0, 5.0])


def test_split_is_seeded_disjoint_and_eighty_twenty() -> None:
    trials = list(range(50))
    train, test = split_trials(trials, 0.2, seed=4)
    assert len(test) == 10 and len(train) == 40
    assert sorted(train + test) == trials
    assert split_trials(trials, 0.2, seed=4) == (train, test)
    assert split_trials(trials, 0.2, seed=5) != (train, test)


def test_minimum_trials_leaves_enough_training_rows() -> None:
    n = minimum_trials(16, 0.2)
    train, test = split_trials(list(range(n)), 0.2, 0)
    assert len(train) >= 16 and test
    shorter, _ = split_trials(list(range(n - 1)), 0.2, 0)
    assert len(shorter) < 16


def test_minimum_trials_ends_for_any_fraction_below_one_and_refuses_the_rest() -> None:
    assert minimum_trials(16, 0.5) == 32
    n = minimum_trials(16, 1 - 1e-9)
    assert n - round((1 - 1e-9) * n) >= 16 > (n - 1) - round((1 - 1e-9) * (n - 1))
    for fraction in (0.0, 1.0, 1.5, -0.2):
        with pytest.raises(ValueError, match="not between 0 and 1"):
            minimum_trials(16, fraction)


def test_fit_split_predicts_only_the_test_trials() -> None:
    rng = np.random.default_rng(5)
    a_true = rng.normal(size=(16, 4))
    rows = {t: rng.normal(size=16) for t in range(25)}
    labels = {t: rows[t] @ a_true for t in range(25) if t != 3}
    fit = fit_split(rows, labels, 0.2, seed=1, intercept=False)
    assert 3 not in fit.train + fit.test
    assert set(fit.predictions) == set(fit.test)
    for t in fit.test:
        assert np.allclose(fit.predictions[t], labels[t])


def test_splits_take_any_integer_seed() -> None:
    trials = list(range(30))
    assert split_trials(trials, 0.2, seed=[1, -4]) == split_trials(trials, 0.2, seed=[1, -4])
    assert split_trials(trials, 0.2, seed=7) == split_trials(trials, 0.2, seed=[7])
