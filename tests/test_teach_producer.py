"""The teach chain on a small seeded producer run, with the committed lapel model: VAR beats the baseline."""

from __future__ import annotations

from pathlib import Path

import pytest

from consumers.teach import Proposer
from producers.teach import teach_session
from schemas import topics
from schemas.teach import BASELINE_GRASP, TEACH_EVALUATION, USER_GRASP, TeachEvaluation
from tests.test_teach_chain import Events, chain, of, run

MODEL = Path(__file__).resolve().parent.parent / "recordings" / "models" / "lapel.json"


@pytest.fixture(scope="module")
def evaluation() -> tuple[Events, Events, TeachEvaluation]:
    model = MODEL.read_bytes()
    events = list(teach_session(seed=5, trials=30, buttons=2, propose=Proposer(model), frames_per_trial=1))
    derived = run(chain(model), events)
    (result,) = of(derived, TEACH_EVALUATION)
    assert isinstance(result, TeachEvaluation)
    return events, derived, result


def test_replayed_proposals_are_the_ones_the_user_started_from(
        evaluation: tuple[Events, Events, TeachEvaluation]) -> None:
    events, derived, _ = evaluation
    proposals = of(derived, BASELINE_GRASP)
    assert [p.trial for p in proposals] == list(range(30))
    assert len(of(derived, USER_GRASP)) == 30
    assert not [t for t, _ in derived if "skipped" in t]
    assert sum(t == topics.LEAP_GESTURE for t, _ in events) == 30


def test_var_beats_the_baseline_on_a_small_producer_run(evaluation: tuple[Events, Events, TeachEvaluation]) -> None:
    _, _, result = evaluation
    summary = {s.source: s for s in result.summaries}
    base, var = summary["baseline"], summary["var"]
    assert base.trials == var.trials == 6
    assert base.mean_error_cm is not None and var.mean_error_cm is not None
    assert var.mean_error_cm < 0.5 * base.mean_error_cm
    assert result.repeated is not None and result.repeated.var_wins >= 0.9 * result.repeated.splits
    assert result.repeated.ratio_mean < 0.5
