"""``eventlog view`` of the experiments' result reports: VAR model, skips, robot results and evaluations."""

from __future__ import annotations

import pytest
from rerun.chunk import ChunkStore, RrdReader

from eventlog.files.writer import LogWriter
from eventlog.view import convert
from schemas import LaserEvaluation, LaserGraspResult, ObjectSuccess, topics
from schemas.teach import (
    TEACH_EVALUATION,
    VAR_MODEL,
    SourceSummary,
    SplitStatistics,
    TeachEvaluation,
    TeachSkip,
    VarModel,
    skipped_topic,
)
from tests.view_logs import header


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> ChunkStore:
    folder = tmp_path_factory.mktemp("reports")
    with LogWriter(folder / "results.mcap") as w:
        w.write(VAR_MODEL, VarModel(header=header(0, 10), seed=3, test_fraction=0.2, train_trials=[0, 1, 2, 3],
                                    test_trials=[4], rows=17, cols=4, A=[0.0] * 68, intercept=True,
                                    train_rms=[3.0, 2.5, 0.004, 0.1]))
        w.write(skipped_topic("teach.lapel"), TeachSkip(header=header(0, 20), consumer="teach.lapel", trial=-1,
                                                        topic=topics.KINECT_DEPTH, reason="no calibration yet"))
        none = SourceSummary(source="var", trials=1, not_found=1, mean_error_cm=None, std_error_cm=None,
                             mean_abs_z_error_mm=None, mean_abs_theta_error_rad=None, mean_truth_error_cm=None,
                             on_shirt_share=0.0, good_share=0.0)
        base = SourceSummary(source="baseline", trials=1, not_found=0, mean_error_cm=4.25, std_error_cm=0.0,
                             mean_abs_z_error_mm=3.0, mean_abs_theta_error_rad=0.2, mean_truth_error_cm=3.5,
                             on_shirt_share=1.0, good_share=1.0)
        w.write(TEACH_EVALUATION, TeachEvaluation(
            header=header(0, 30), buttons=[2], trials=5, seed=3, test_trials=[4], rows=[], summaries=[base, none],
            repeated=SplitStatistics(splits=10, baseline_mean_cm=4.0, baseline_std_cm=0.5, var_mean_cm=3.0,
                                     var_std_cm=0.4, ratio_mean=0.75, ratio_std=0.1, var_not_found_mean=0.1,
                                     var_wins=8)))
        w.write(topics.LASER_RESULT, LaserGraspResult(header=header(0, 40), trial=0, object_id="A", mode="right",
                                                      success=True, stage="done", object_lift_m=0.4, duration_s=12.5))
        w.write(topics.LASER_RESULT, LaserGraspResult(header=header(1, 50), trial=1, object_id="B", mode="right",
                                                      success=False, reason="ik: out of reach", stage="ik"))
        w.write(topics.LASER_EVALUATION, LaserEvaluation(
            header=header(0, 60), population="developer", trials=2, successes=1, rate=0.5, paper_rate=0.9,
            objects=[ObjectSuccess(object_id="A", trials=1, successes=1, rate=1.0, failures={}, paper_rate=1.0),
                     ObjectSuccess(object_id="B", trials=1, successes=0, rate=0.0, failures={"ik": 1})]))
    stats = convert([folder / "results.mcap"], folder / "results.rrd")
    assert not stats.as_text
    return RrdReader(folder / "results.rrd").stream().collect()


def texts(store: ChunkStore, entity: str, component: str = "TextLog:text") -> list[str]:
    column = store.reader(index="sim_time", contents=entity).to_arrow_table().column(f"{entity}:{component}")
    return [row[0] for row in column.to_pylist()]


def test_var_model_and_skips_are_text_logs(store: ChunkStore) -> None:
    assert texts(store, f"/log/{VAR_MODEL}") == [
        "VAR model (seed 3): 4 training, 1 test trials, 17x4 with intercept; "
        "training RMS u px 3, v px 2.5, z m 0.004, theta rad 0.1"]
    assert texts(store, "/log/eventlog/teach/skipped/teach.lapel") == [
        f"teach.lapel skipped {topics.KINECT_DEPTH} (trial -1): no calibration yet"]


def test_robot_results_say_how_each_trial_went(store: ChunkStore) -> None:
    assert texts(store, "/log/laser/result") == [
        "trial 0: grasped A (right drag), lifted 0.40 m in 12.5 s", "trial 1: B failed at ik: ik: out of reach"]


def test_evaluations_are_markdown_tables(store: ChunkStore) -> None:
    teach = texts(store, "/reports/teach", "TextDocument:text")[0]
    assert "| baseline | 1 | 0 | 4.25 |" in teach and "| var | 1 | 1 | – | – |" in teach
    assert "VAR better in 8" in teach
    laser = texts(store, "/reports/laser/developer", "TextDocument:text")[0]
    assert "1 of 2 grasps (50%; paper 90%)" in laser and "| B | 1 | 0 | 0% |  | ik 1 |" in laser
