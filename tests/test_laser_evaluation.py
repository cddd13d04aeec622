"""The laser experiment's evaluation: per-object success by population, failure kinds, the paper's table."""

from __future__ import annotations

from pathlib import Path

import pytest

from consumers.laser import LaserEvaluationConsumer
from consumers.laser.evaluation import NO_RESULT, PAPER_SUBJECTS_RATE, failure_kind
from eventlog.experiments import laser_spread
from eventlog.experiments.laser import paper_objects_rate, plot_table, table_rows
from schemas import Header, TrialStart, topics
from schemas.laser import LaserGraspResult


def _trial(trial: int, object_id: str, user: int = 0, attempt: int = 0) -> TrialStart:
    return TrialStart(header=Header(trial, trial * 10), trial=trial, scenario="laser", object_id=object_id,
                      drag_mode="left", user=user, attempt=attempt)


def _result(trial: int, object_id: str, success: bool, reason: str = "") -> LaserGraspResult:
    return LaserGraspResult(header=Header(trial, trial * 10 + 5), trial=trial, object_id=object_id, mode="left",
                            success=success, reason=reason, stage="done" if success else "lift")


@pytest.fixture()
def evaluations():
    consumer = LaserEvaluationConsumer()
    outcomes = {  # object: the developer's attempts (user 0), then three simulated users
        "G": [(0, False), (0, True), (1, True), (2, False), (3, True)],
        "L": [(0, False), (1, False), (2, True), (3, False)],
    }
    trial = 0
    for object_id, runs in outcomes.items():
        attempts = 0
        for user, ok in runs:
            attempt, attempts = (attempts, attempts + 1) if user == 0 else (0, attempts)
            consumer.on_event(topics.TRIAL, _trial(trial, object_id, user, attempt))
            if not (object_id == "L" and user == 3):  # that user never released the button: no result
                reason = "" if ok else ("emergency stop: the hand touched the base" if user == 0 else
                                        "slipped: the object is not between the fingers (rose 1.0 cm)")
                consumer.on_event(topics.LASER_RESULT, _result(trial, object_id, ok, reason))
            trial += 1
    return {e.population: e for _, e in consumer.finish()}


def test_user_0_is_the_developer_who_grasps_an_object_when_one_of_his_attempts_lifts_it(evaluations) -> None:
    dev, users = evaluations["developer"], evaluations["subjects"]
    assert (dev.trials, dev.successes) == (2, 1) and dev.paper_rate == pytest.approx(0.5)
    assert [(o.object_id, o.successes, o.trials, o.attempts, o.paper_rate) for o in dev.objects] == [
        ("G", 1, 1, 2, 1.0), ("L", 0, 1, 1, 0.0)]
    assert dev.objects[0].failures == dev.objects[1].failures == {"emergency stop": 1}
    assert (users.trials, users.successes, users.paper_rate) == (6, 3, PAPER_SUBJECTS_RATE)
    g, controller = users.objects
    assert g.failures == {"slipped": 1} and g.rate == pytest.approx(2 / 3) and g.paper_rate == 1.0
    assert controller.failures == {failure_kind(NO_RESULT): 1, "slipped": 1} and controller.paper_rate is None
    assert g.attempts == g.trials == 3


def test_the_table_beside_the_paper(evaluations, tmp_path: Path) -> None:
    rows = table_rows(evaluations)
    assert rows[0] == ("G sponge", "grasped (2 attempts)", "grasped", "2/3 (67%)", "100.0%",
                       "developer: emergency stop; slipped x1")
    assert rows[1][:5] == ("L game controller", "failed", "failed", "1/3 (33%)", "-")
    assert rows[1][5].startswith("developer: emergency stop")
    assert paper_objects_rate(evaluations["subjects"]) == pytest.approx(2 / 3)
    plot_table(rows, tmp_path / "table.png", seed=0, users=3)
    assert (tmp_path / "table.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_spread_over_seeds_pools_objects_with_wilson_intervals(evaluations) -> None:
    summary = laser_spread.spread([evaluations, evaluations])
    g, controller = summary["objects"]["G"], summary["objects"]["L"]
    assert (g["developer"]["k"], g["developer"]["n"], g["developer_attempts"]) == (2, 2, 4)
    assert (controller["developer"]["k"], controller["developer"]["n"]) == (0, 2)
    assert (g["users"]["k"], g["users"]["n"]) == (4, 6) and g["users_failures"] == {"slipped": 2}
    assert g["users"]["low"] < 4 / 6 < g["users"]["high"]
    assert (g["paper_users"]["k"], g["paper_users"]["n"]) == (8, 8) and controller["paper_users"] is None
    assert (summary["subjects"]["k"], summary["subjects"]["n"]) == (6, 12)
    # the paper's figures over the objects run (G and L): its developer grasped G, not L; its subjects dragged G only
    assert (summary["paper_developer"]["k"], summary["paper_developer"]["n"]) == (1, 2)
    assert (summary["paper_subjects"]["k"], summary["paper_subjects"]["n"]) == (8, 8)
    assert laser_spread.rate_text(g["users"]).startswith("4/6 67% [")


def test_the_papers_figures_are_taken_over_the_objects_run() -> None:
    def k_n(figure: dict | None) -> tuple[int, int] | None:
        return None if figure is None else (figure["k"], figure["n"])

    everything, six = "ABCDEFGHIJKL", "CAFGKJ"
    assert k_n(laser_spread.paper_developer(everything)) == (11, 12)
    assert k_n(laser_spread.paper_developer("L")) == (0, 1)
    for objects in (everything, six):  # all six of the subjects' objects: the reported 78.1% of 48
        assert k_n(laser_spread.paper_subjects(objects)) == (37, 48)
        assert laser_spread.paper_objects_label(objects) == "on the paper's six objects"
    assert k_n(laser_spread.paper_subjects("BCA")) == (12, 16)  # C 7/8 and A 5/8 (Sec. 4.3.2)
    assert laser_spread.paper_objects_label("BCA") == "on the paper's objects here (2 of 6)"
    assert laser_spread.paper_subjects("BDL") is None
    # the rate printed beside a run: the reported 78.1% for all six, else the eighths' rate
    assert laser_spread.paper_subjects_rate(everything) == laser_spread.PAPER_SUBJECTS_RATE == 0.781
    assert laser_spread.paper_subjects_rate("BCA") == 0.75 and laser_spread.paper_subjects_rate("BDL") is None
