"""The convergence report: bag and JSON in, Markdown table and Fig. 7a–c PNGs out.

The bags are written with the project's real writer (Rosbag2McapWriter) and messages serialized
by rclpy, with synthetic trials whose errors are known: trial j has the error
e_j[k] = A·0.5^(j-1)·sin(2πk/N) (plus a small offset), so e_max and e_rms fall by half per trial.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.image import imread
from rclpy.serialization import serialize_message

from pneumatic_joint_bringup.experiment_config import ExperimentConfig, trial_entry
from pneumatic_joint_bringup.experiment_config import report as experiment_report
from pneumatic_joint_bringup.report import cli
from pneumatic_joint_bringup.report.bag_reader import load_trials_from_bag
from pneumatic_joint_bringup.report.errors import ReportError
from pneumatic_joint_bringup.report.figures import (
    FIGURES,
    error_trials,
    figure_convergence,
    figure_error,
    figure_tracking,
    tracking_trials,
)
from pneumatic_joint_bringup.report.json_reader import load_trials_from_json
from pneumatic_joint_bringup.report.markdown import _number, markdown_table, write_report
from pneumatic_joint_bringup.report.run_report import CONVERGENCE_FIGURE
from pneumatic_joint_bringup.report.run_report import write_report as write_run_report
from pneumatic_joint_bringup.report.trials import DEFAULT_SAMPLE_PERIOD, Trial, convergence_summary
from pneumatic_joint_control.gain_values import gain_values
from pneumatic_joint_control.joint_controller import ControllerGains
from pneumatic_joint_description.profile import load_profile
from pneumatic_joint_description.robot import Robot, RobotJoint
from pneumatic_joint_ilc.law_config import DEFAULT_LAW
from pneumatic_joint_msgs.msg import FeedforwardTable, RunEvent, TrialResult, TrialSample
from pneumatic_joint_recorder.bag_metadata import qos_profile_dict
from pneumatic_joint_recorder.bag_writer import Rosbag2McapWriter

N = 100  # samples per trial
DT = 2e-3  # s, deliberately not the 1 ms default: the time axis must come from the bag
TRIALS = 20
ABORTED = 8  # this trial stops after 60 samples
CHUNK = 7  # samples per trial_sample chunk: a trial of N ends with a shorter one
T0 = 1_700_000_000_000_000_000
TYPES = {"trial_sample": "pneumatic_joint_msgs/msg/TrialSample",
         "trial_result": "pneumatic_joint_msgs/msg/TrialResult",
         "run_event": "pneumatic_joint_msgs/msg/RunEvent",
         "feedforward_table": "pneumatic_joint_msgs/msg/FeedforwardTable"}
SRC = Path(__file__).resolve().parents[2] / "pneumatic_joint_bringup"
#: The gains of a run event, as a controller of one joint fills them (rosbags cannot read a
#: float64[] without values: it pads it as if it had some).
GAINS = {name: [value] for name, value in gain_values(ControllerGains()).items()}
#: The columns of report.md's table of trials, as its readers expect them.
TABLE_HEADER = ("trial", "e_max_deg", "e_rms_deg", "start_error_deg", "complete", "table")


# --- synthetic runs ----------------------------------------------------------------------------
def reference(n: int = N) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)
    return math.radians(30.0) * (10 * s**3 - 15 * s**4 + 6 * s**5)  # a smooth 0 → 30° move


def error(trial: int, n: int = N) -> np.ndarray:
    k = np.arange(n)
    return math.radians(2.0) * 0.5 ** (trial - 1) * (np.sin(2 * np.pi * k / n) + 0.1)


def trial_spec(trial: int, samples: int = N, trajectory_id: str = "traj-a",
               complete: bool | None = None, abort_reason: str = "") -> dict:
    e = error(trial)[:samples]
    complete = samples == N if complete is None else complete
    return {"trial": trial, "trajectory_id": trajectory_id, "samples": samples,
            "complete": complete, "abort_reason": abort_reason or ("" if complete else "stopped"),
            "e_max": float(np.max(np.abs(e))), "e_rms": float(np.sqrt(np.mean(e**2))),
            "table_trial": trial if trial > 1 else 0,
            "table_source": "matched" if trial > 1 else "none", "result": True}


def default_run() -> list[dict]:
    return [trial_spec(j, 60 if j == ABORTED else N) for j in range(1, TRIALS + 1)]


class BagBuilder:
    """Writes trial topics in log-time order, 1 ms apart."""

    def __init__(self, path: Path, namespace: str = "") -> None:
        self.bag = Rosbag2McapWriter(path)
        self.ns = namespace
        self.t = T0
        for name, type_name in TYPES.items():
            self.bag.add_topic(f"{namespace}/{name}", type_name, [qos_profile_dict()])

    def put(self, name: str, msg) -> None:
        self.t += 1_000_000
        self.bag.write(f"{self.ns}/{name}", serialize_message(msg), self.t)

    def event(self, trajectory_id: str, sample_period: float = DT) -> None:
        self.put("run_event", RunEvent(event="started", trajectory_id=trajectory_id,
                                       repetitions=TRIALS, samples=N,
                                       sample_period=sample_period, learning=True, **GAINS))

    def table(self, trajectory_id: str, trial: int, sample_period: float = DT) -> None:
        self.put("feedforward_table", FeedforwardTable(
            trajectory_id=trajectory_id, trial=trial, sample_period=sample_period,
            name=["joint"], delay=[3], law="p", convergence_bound=[0.8], samples=N,
            torque=[0.0] * N))

    def trial(self, spec: dict, shuffle: bool = False) -> None:
        ref, e = reference(), error(spec["trial"])
        recorded = spec.get("recorded", spec["samples"])
        chunks = [range(k, min(k + CHUNK, recorded)) for k in range(0, recorded, CHUNK)]
        if shuffle:  # received out of order, one chunk twice: the reader sorts by k
            chunks[3], chunks[4] = chunks[4], chunks[3]
            chunks.insert(6, chunks[5])
        for ks in chunks:
            self.put("trial_sample", TrialSample(
                trial=spec["trial"], k_first=ks[0], count=len(ks),
                trajectory_id=spec["trajectory_id"], reference=[ref[k] for k in ks],
                angle=[ref[k] - e[k] for k in ks], error=[e[k] for k in ks],
                feedforward_torque=[0.01 * spec["trial"]] * len(ks),
                feedback_torque=[-0.02 * k for k in ks]))
        if spec["result"]:
            self.put("trial_result", TrialResult(
                trial=spec["trial"], trajectory_id=spec["trajectory_id"], name=["joint"],
                joint_trajectory_id=[spec["trajectory_id"]], learning=True,
                samples=spec["samples"], expected_samples=N, complete=spec["complete"],
                abort_reason=spec["abort_reason"], e_max=[spec["e_max"]],
                e_rms=[spec["e_rms"]], table_trial=[spec["table_trial"]],
                table_source=[spec["table_source"]], start_angle_error=[0.0],
                start_velocity=[0.0]))

    def close(self) -> None:
        self.bag.close()


def write_bag(path: Path, specs: list[dict], namespace: str = "", event: bool = True,
              table: bool = False, shuffle: bool = False) -> Path:
    builder = BagBuilder(path, namespace)
    if event:
        builder.event(specs[0]["trajectory_id"])
    for spec in specs:
        if table:
            builder.table(spec["trajectory_id"], spec["trial"])
        builder.trial(spec, shuffle=shuffle)
    builder.close()
    return path


@pytest.fixture(scope="module")
def run_bag(tmp_path_factory) -> Path:
    return write_bag(tmp_path_factory.mktemp("bags") / "run", default_run(), shuffle=True)


@pytest.fixture(scope="module")
def bag_report(run_bag, tmp_path_factory):
    data = load_trials_from_bag(run_bag)
    out = tmp_path_factory.mktemp("report")
    return data, write_report(data, out, title="Test run")


def parse_markdown_table(text: str) -> list[dict]:
    """The trial rows of a report.md as dicts of strings (the inverse of the table writer)."""
    lines = text.splitlines()
    header = "| " + " | ".join(TABLE_HEADER) + " |"
    try:
        start = lines.index(header) + 2
    except ValueError:
        return []
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        cells = [c.strip().replace("\\|", "|")
                 for c in _split_row(line.strip().strip("|"))]
        rows.append(dict(zip(TABLE_HEADER, cells, strict=True)))
    return rows


def _split_row(row: str) -> list[str]:
    cells, current, escaped = [], "", False
    for ch in row:
        if ch == "|" and not escaped:
            cells.append(current)
            current = ""
        else:
            current += ch
        escaped = ch == "\\" and not escaped
    cells.append(current)
    return cells


def md_summary(text: str) -> dict[str, list[str]]:
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[0] in ("e_max", "e_rms"):
            rows[cells[0]] = cells[1:]
    return rows


def assert_png(path: Path, min_size=(400, 600)) -> np.ndarray:
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", path
    image = imread(path)
    height, width = image.shape[:2]
    assert height >= min_size[0] and width >= min_size[1], (path, image.shape)
    assert float(np.std(image[..., :3])) > 0.01, f"{path} is blank"
    return image


# --- reading a bag -----------------------------------------------------------------------------
def test_bag_trials_have_results_and_sorted_series(run_bag):
    data = load_trials_from_bag(run_bag)
    specs = default_run()
    assert data.kind == "bag" and data.trajectory_id == "traj-a"
    assert data.sample_period == DT and data.sample_period_source == "run_event"
    assert [t.trial for t in data.trials] == list(range(1, TRIALS + 1))
    for t, spec in zip(data.trials, specs, strict=True):
        assert (t.e_max, t.e_rms, t.complete, t.samples, t.abort_reason, t.table_source,
                t.table_trial) == (spec["e_max"], spec["e_rms"], spec["complete"],
                                   spec["samples"], spec["abort_reason"],
                                   spec["table_source"], spec["table_trial"])
        s = t.series
        assert s.k.tolist() == list(range(spec["samples"]))  # sorted, the duplicate once
        np.testing.assert_array_equal(s.error, error(t.trial)[:spec["samples"]])
        np.testing.assert_array_equal(s.reference, reference()[:spec["samples"]])
        np.testing.assert_allclose(s.angle, s.reference - s.error, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(s.feedforward_torque, np.full(s.k.size, 0.01 * t.trial))
        np.testing.assert_allclose(s.time(data.sample_period), s.k * DT)
    assert data.trial(ABORTED).complete is False
    assert data.notes == []


def test_namespaced_bag_and_namespace_errors(tmp_path):
    bag = write_bag(tmp_path / "wrist", [trial_spec(j) for j in (1, 2, 3)], namespace="/wrist")
    for namespace in ("/wrist", "wrist", "/wrist/"):
        data = load_trials_from_bag(bag, namespace)
        assert [t.trial for t in data.trials] == [1, 2, 3] and data.namespace == "/wrist"
    with pytest.raises(ReportError, match=r"root namespace .*under /wrist"):
        load_trials_from_bag(bag)
    with pytest.raises(ReportError, match="namespace /hand"):
        load_trials_from_bag(bag, "/hand")


def test_runs_in_one_bag_are_separated(tmp_path):
    first = [trial_spec(j, trajectory_id="traj-a") for j in (1, 2, 3)]
    second = [trial_spec(j, trajectory_id="traj-a") for j in (1, 2)]  # same trajectory again
    third = [trial_spec(j, trajectory_id="traj-b") for j in (1, 2, 3, 4)]
    builder = BagBuilder(tmp_path / "runs")
    for spec in first + second + third:  # no run_event: trial numbers and ids tell the runs
        builder.trial(spec)
    builder.close()
    data = load_trials_from_bag(tmp_path / "runs")
    assert data.trajectory_id == "traj-b" and [t.trial for t in data.trials] == [1, 2, 3, 4]
    assert "3 runs" in data.notes[0]
    assert [t.trial for t in load_trials_from_bag(tmp_path / "runs", run=2).trials] \
        == [1, 2]
    one = load_trials_from_bag(tmp_path / "runs", run=1)
    assert one.trajectory_id == "traj-a" and [t.trial for t in one.trials] == [1, 2, 3]
    assert all(t.series.samples == N for t in one.trials)
    with pytest.raises(ReportError, match="holds 3 run"):
        load_trials_from_bag(tmp_path / "runs", run=4)
    # A run stopped in trial 2, then the same trajectory again from trial 1.
    builder = BagBuilder(tmp_path / "restart")
    for spec in [trial_spec(1), trial_spec(2, samples=30), *map(trial_spec, (1, 2, 3))]:
        builder.trial(spec)
    builder.close()
    stopped = load_trials_from_bag(tmp_path / "restart", run=1)
    assert [(t.trial, t.series.samples, t.complete) for t in stopped.trials] == [
        (1, N, True), (2, 30, False)]
    again = load_trials_from_bag(tmp_path / "restart")
    assert [(t.trial, t.series.samples) for t in again.trials] == [(1, N), (2, N), (3, N)]


def test_a_second_controllers_messages_are_left_out_of_the_run(tmp_path):
    """A run the bag saw start holds the messages of the controller that started it (the
    source of its start event): a second controller's results, samples and events of the
    same trajectory, interleaved, are counted and left out."""
    builder = BagBuilder(tmp_path / "two")
    builder.event("traj-a")  # the run's controller: source 0
    for j in (1, 2):
        builder.put("trial_result", TrialResult(
            source=7, trial=j, trajectory_id="traj-a", learning=True, samples=N,
            expected_samples=N, complete=True, e_max=[9.0], e_rms=[9.0], table_trial=[0],
            table_source=["none"], start_angle_error=[0.0], start_velocity=[0.0]))
        builder.put("trial_sample", TrialSample(
            source=7, trial=j, k_first=0, count=1, trajectory_id="traj-a", reference=[0.0],
            angle=[0.0], error=[9.0], feedforward_torque=[0.0], feedback_torque=[0.0]))
        builder.trial(trial_spec(j))
    builder.put("run_event", RunEvent(source=7, event="aborted", trajectory_id="traj-a",
                                      **GAINS))
    builder.close()
    data = load_trials_from_bag(tmp_path / "two")
    expected = [trial_spec(j) for j in (1, 2)]
    assert [(t.trial, t.e_max, t.series.samples) for t in data.trials] == [
        (s["trial"], s["e_max"], N) for s in expected]
    assert any("5 messages of another controller" in note for note in data.notes), data.notes


def test_a_robot_bag_s_chunks_are_read_per_joint(tmp_path):
    """The chunks of a robot of two joints are sample-major: each joint's series is every
    second value, from its own index; a chunk whose arrays are not count × joints long ends
    the report with the reason."""
    builder = BagBuilder(tmp_path / "pair")
    e = error(1)
    for k0 in range(0, N, CHUNK):
        ks = range(k0, min(k0 + CHUNK, N))
        builder.put("trial_sample", TrialSample(
            trial=1, k_first=k0, count=len(ks), trajectory_id="traj-a",
            reference=[v for k in ks for v in (0.0, 1.0)], angle=[0.0, 1.0] * len(ks),
            error=[v for k in ks for v in (e[k], -2 * e[k])],
            feedforward_torque=[0.0] * 2 * len(ks), feedback_torque=[0.0] * 2 * len(ks)))
    builder.close()
    with pytest.raises(ReportError, match=r"robot's bag \(2 values of"):
        load_trials_from_bag(tmp_path / "pair")
    for joint, scale, value in ((0, 1.0, 0.0), (1, -2.0, 1.0)):
        (trial,) = load_trials_from_bag(tmp_path / "pair", joint=joint).trials
        assert trial.series.k.tolist() == list(range(N))
        np.testing.assert_array_equal(trial.series.error, scale * e)
        np.testing.assert_array_equal(trial.series.reference, np.full(N, value))
    with pytest.raises(ReportError, match="no joint 2"):
        load_trials_from_bag(tmp_path / "pair", joint=2)
    builder = BagBuilder(tmp_path / "malformed")
    builder.put("trial_sample", TrialSample(
        trial=1, k_first=0, count=2, trajectory_id="traj-a", reference=[0.0] * 3,
        angle=[0.0] * 3, error=[0.0] * 3, feedforward_torque=[0.0] * 3,
        feedback_torque=[0.0] * 3))
    builder.close()
    with pytest.raises(ReportError, match=r"3 values of '\w+' for 2 samples: not count × joints"):
        load_trials_from_bag(tmp_path / "malformed")


def test_sample_period_sources(tmp_path):
    specs = [trial_spec(1)]
    bare = load_trials_from_bag(write_bag(tmp_path / "bare", specs, event=False))
    assert bare.sample_period == DEFAULT_SAMPLE_PERIOD
    assert bare.sample_period_source.startswith("default")
    table = load_trials_from_bag(write_bag(tmp_path / "table", specs, event=False,
                                               table=True))
    assert (table.sample_period, table.sample_period_source) == (DT, "feedforward_table")
    assert table.info["convergence_bound"] == 0.8 and table.info["law"] == "p"
    given = load_trials_from_bag(tmp_path / "table", sample_period=5e-3)
    assert (given.sample_period, given.sample_period_source) == (5e-3, "given")


def test_trial_without_result_and_result_without_samples(tmp_path):
    builder = BagBuilder(tmp_path / "partial")
    builder.event("traj-a")
    builder.trial(trial_spec(1))
    no_samples = trial_spec(2)
    no_samples.update(recorded=0, e_max=0.01, e_rms=0.005)
    builder.trial(no_samples)  # a result whose samples were not recorded
    last = trial_spec(3, samples=40)
    last["result"] = False  # the recording stopped during trial 3
    builder.trial(last)
    builder.close()
    data = load_trials_from_bag(tmp_path / "partial")
    one, two, three = data.trials
    assert one.complete and one.series.samples == N
    assert two.series is None and two.e_max == 0.01
    assert not three.has_result and not three.complete and three.series.samples == 40
    assert three.e_max == pytest.approx(last["e_max"]) and three.e_rms == pytest.approx(
        last["e_rms"])
    assert any("trial 2: no trial_sample" in n for n in data.notes)
    assert any("trial 3: no trial_result" in n for n in data.notes)
    path = write_report(data, tmp_path / "out")
    assert [r["trial"] for r in parse_markdown_table(path.read_text())] == ["1", "2", "3"]
    assert figure_error(data) is not None


# --- the report --------------------------------------------------------------------------------
def test_markdown_table_equals_the_bag(bag_report):
    data, path = bag_report
    assert path.name == "report.md"
    text = path.read_text(encoding="utf-8")
    assert text.startswith("# Test run\n")
    rows = parse_markdown_table(text)
    specs = default_run()
    assert [int(r["trial"]) for r in rows] == [s["trial"] for s in specs]
    for row, spec in zip(rows, specs, strict=True):
        assert float(row["e_max_deg"]) == pytest.approx(math.degrees(spec["e_max"]), abs=5e-5)
        assert float(row["e_rms_deg"]) == pytest.approx(math.degrees(spec["e_rms"]), abs=5e-5)
        assert row["complete"] == ("yes" if spec["complete"] else "no (stopped)")
        assert row["table"] == ("none" if spec["trial"] == 1
                                else f"matched (trial {spec['trial']})")
    # Summary: first and last complete trial, reduction factor 2^19 for both.
    summary = md_summary(text)
    e_max_1, e_max_20 = (math.degrees(default_run()[i]["e_max"]) for i in (0, -1))
    assert float(summary["e_max"][0]) == pytest.approx(e_max_1, abs=5e-5)
    assert float(summary["e_max"][1]) == pytest.approx(e_max_20, rel=1e-3)
    assert summary["e_max"][2] == f"{2**19:.3g}×" == summary["e_rms"][2]
    s = convergence_summary(data)
    assert (s["first"], s["last"]) == (1, 20)
    assert s["e_max_reduction"] == pytest.approx(2**19) == s["e_rms_reduction"]
    assert "Incomplete trials (not used by the learning): 8." in text
    for name in FIGURES.values():
        assert f"]({name})" in text


def test_pngs_are_valid_images(bag_report):
    _, path = bag_report
    for name in FIGURES.values():
        image = assert_png(path.parent / name)
        assert image.shape[1] > image.shape[0]  # landscape


def test_figures_show_the_data(bag_report):
    data, _ = bag_report
    # Fig. 7c: e_max and e_rms in degrees per trial on a log axis.
    fig = figure_convergence(data)
    ax = fig.axes[0]
    assert ax.get_yscale() == "log"
    lines = {line.get_label(): line for line in ax.lines}
    e_max = next(v for k, v in lines.items() if "max" in k)
    e_rms = next(v for k, v in lines.items() if "rms" in k)
    assert list(e_max.get_xdata()) == list(range(1, TRIALS + 1))
    np.testing.assert_allclose(e_max.get_ydata(), [t.e_max_deg for t in data.trials])
    np.testing.assert_allclose(e_rms.get_ydata(), [t.e_rms_deg for t in data.trials])
    assert list(lines["incomplete trial"].get_xdata()) == [ABORTED]
    assert "trial" in ax.get_xlabel() and "[deg]" in ax.get_ylabel()
    assert ax.get_title() and len(fig.legends) == 1
    assert [t.get_text() for t in fig.legends[0].get_texts()][-1] == "incomplete trial"
    # Fig. 7b: trials 1, 5 and 20, error in degrees over t = k·T_s.
    ax = figure_error(data).axes[0]
    curves = [line for line in ax.lines if line.get_label().startswith("trial")]
    assert [c.get_label().split(":")[0] for c in curves] == ["trial 1", "trial 5", "trial 20"]
    for curve, trial in zip(curves, (1, 5, 20), strict=True):
        np.testing.assert_allclose(curve.get_xdata(), np.arange(N) * DT)
        np.testing.assert_allclose(curve.get_ydata(), np.degrees(error(trial)))
    assert "[s]" in ax.get_xlabel() and "[deg]" in ax.get_ylabel()
    # Fig. 7a: reference and angle of trials 1 and 20 in degrees.
    ax = figure_tracking(data).axes[0]
    labels = [line.get_label() for line in ax.lines]
    assert labels[0].startswith("reference") and "trial 1" in labels[1] \
        and "trial 20" in labels[2]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), np.degrees(reference()))
    np.testing.assert_allclose(ax.lines[2].get_ydata(),
                               np.degrees(reference() - error(20)))
    assert "[s]" in ax.get_xlabel() and "[deg]" in ax.get_ylabel()


def test_error_figure_takes_those_present(tmp_path):
    five = load_trials_from_bag(write_bag(tmp_path / "five",
                                              [trial_spec(j) for j in range(1, 6)]))
    assert [t.trial for t in error_trials(five)] == [1, 5]
    three = load_trials_from_bag(write_bag(tmp_path / "three",
                                               [trial_spec(j) for j in range(1, 4)]))
    assert [t.trial for t in error_trials(three)] == [1, 3]  # the last one added
    assert [t.trial for t in tracking_trials(three)] == [1, 3]


def test_json_report_gives_table_and_convergence_only(tmp_path):
    started = time.monotonic()
    entries = [trial_entry(SimpleNamespace(trial=j, e_max=s["e_max"], e_rms=s["e_rms"],
                                           complete=s["complete"], table_source="matched",
                                           start_angle_error=1e-4 * j, start_velocity=0.0),
                           started)
               for j, s in enumerate(default_run()[:6], 1)]
    config = ExperimentConfig(trials=6)
    document = experiment_report(config, config.joint_robot(), "traj-json", [entries],
                                 [{"convergence_bound": 0.9}])
    source = tmp_path / "r.json"
    source.write_text(json.dumps(document))
    data = load_trials_from_json(source)
    assert not data.has_series and data.kind == "json" and data.trajectory_id == "traj-json"
    assert data.info["law"] == DEFAULT_LAW and data.info["mode"] == "offline"
    assert data.info["convergence_bound"] == 0.9 and data.info["profile"] == "default_joint"
    path = write_report(data, tmp_path / "out")
    rows = parse_markdown_table(path.read_text())
    assert [(int(r["trial"]), float(r["e_max_deg"]), float(r["e_rms_deg"]),
             float(r["start_error_deg"]), r["complete"], r["table"]) for r in rows] == [
        (e["trial"], round(e["e_max_deg"], 4), round(e["e_rms_deg"], 4),
         float(_number(math.degrees(1e-4 * e['trial']))),
         "yes" if e["complete"] else "no (stopped)" if "abort_reason" in e else "no",
         "matched") for e in entries]
    assert sorted(p.name for p in path.parent.iterdir()) == ["fig7c_convergence.png",
                                                             "report.md"]
    assert_png(path.parent / "fig7c_convergence.png")
    assert "need the time series of a bag" in path.read_text()


def test_the_run_report_has_a_row_and_a_report_per_joint(tmp_path):
    """A report of two joints: each joint's report in its folder, the summary row of each
    (first and last e_max, their ratio) in report.md; one joint's read back on request."""
    robot = Robot("pair", (RobotJoint("shoulder", load_profile("default_joint")),
                           RobotJoint("hand", load_profile("hand_axis"))))
    runs = [default_run()[:3], default_run()[2:5]]
    joint_trials = [[trial_entry(SimpleNamespace(trial=j, e_max=s["e_max"], e_rms=s["e_rms"],
                                                 complete=True, table_source="matched",
                                                 start_angle_error=0.0, start_velocity=0.0),
                                 0.0) for j, s in enumerate(run, 1)] for run in runs]
    document = experiment_report(ExperimentConfig(trials=3), robot, "traj-pair", joint_trials)
    path = write_run_report(document, tmp_path / "out", "pair run")
    lines = path.read_text().splitlines()
    for name, run in zip(("shoulder", "hand"), runs, strict=True):
        row = next(line for line in lines if line.startswith(f"| [{name}]"))
        first, last = math.degrees(run[0]["e_max"]), math.degrees(run[-1]["e_max"])
        assert f"| {first:.4f} | {last:.4f} (trial 3) | {first / last:.1f}x |" in row, row
        assert (tmp_path / "out" / name / "report.md").is_file()
    assert_png(tmp_path / "out" / CONVERGENCE_FIGURE)
    source = tmp_path / "pair.json"
    source.write_text(json.dumps(document))
    with pytest.raises(ReportError, match="2 joints: choose a joint"):
        load_trials_from_json(source)
    hand = load_trials_from_json(source, joint=1)
    assert [t.e_max for t in hand.trials] == pytest.approx([s["e_max"] for s in runs[1]])
    assert cli.main(["--json", str(source), "--joint", "2", "--output",
                     str(tmp_path / "none")]) == 2


def test_markdown_cells_are_escaped_and_parse_back():
    trial = Trial(trial=1, e_max=1e-6, e_rms=0.0, complete=False,
                      abort_reason="watchdog | no state", table_source="previous",
                      table_trial=3)
    (row,) = parse_markdown_table("\n".join(markdown_table([trial])))
    assert row == {"trial": "1", "e_max_deg": f"{math.degrees(1e-6):.3e}",
                   "e_rms_deg": "0.0000", "start_error_deg": "—",
                   "complete": "no (watchdog | no state)",
                   "table": "previous (trial 3)"}


# --- errors ------------------------------------------------------------------------------------
def corrupt_inputs(tmp: Path, good_bag: Path) -> dict[str, tuple[str, Path]]:
    mcap = next(good_bag.glob("*.mcap"))
    truncated = tmp / "truncated"
    truncated.mkdir()
    (truncated / "metadata.yaml").write_bytes((good_bag / "metadata.yaml").read_bytes())
    (truncated / mcap.name).write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    garbage = tmp / "garbage"
    garbage.mkdir()
    (garbage / "metadata.yaml").write_bytes((good_bag / "metadata.yaml").read_bytes())
    (garbage / mcap.name).write_bytes(b"\x00not an mcap file" * 64)
    bad_yaml = tmp / "bad_yaml"
    bad_yaml.mkdir()
    (bad_yaml / "metadata.yaml").write_text("rosbag2_bagfile_information: [\n")
    no_meta = tmp / "no_meta"
    no_meta.mkdir()
    (tmp / "plain_file").write_text("x")
    (tmp / "bad.json").write_text('{"trials": [')
    (tmp / "not_report.json").write_text('{"mode": "offline"}')
    (tmp / "bad_entry.json").write_text(
        '{"joints": [{"name": "joint", "trials": [{"trial": 1, "e_rms_deg": 0.1}]}]}')
    (tmp / "empty.json").write_text('{"joints": [{"name": "joint", "trials": []}]}')
    return {
        "missing bag": ("--bag", tmp / "nope"),
        "truncated mcap": ("--bag", truncated),
        "garbage mcap": ("--bag", garbage),
        "bad metadata.yaml": ("--bag", bad_yaml),
        "no metadata.yaml": ("--bag", no_meta),
        "file as bag": ("--bag", tmp / "plain_file"),
        "missing json": ("--json", tmp / "nope.json"),
        "invalid json": ("--json", tmp / "bad.json"),
        "json without trials": ("--json", tmp / "not_report.json"),
        "json bad entry": ("--json", tmp / "bad_entry.json"),
        "json no trials": ("--json", tmp / "empty.json"),
    }


def test_bad_inputs_raise_report_error_and_exit_2(run_bag, tmp_path, capsys):
    for name, (flag, path) in corrupt_inputs(tmp_path, run_bag).items():
        with pytest.raises(ReportError):
            if flag == "--bag":
                load_trials_from_bag(path)
            else:
                load_trials_from_json(path)
        assert cli.main([flag, str(path), "--output", str(tmp_path / "out")]) == 2, name
        err = capsys.readouterr().err
        assert err.startswith("report: error: ") and err.count("\n") == 1, (name, err)
        assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_cli_writes_the_report(run_bag, tmp_path, capsys):
    out = tmp_path / "cli"
    assert cli.main(["--bag", str(run_bag), "--output", str(out)]) == 0
    assert "20 trials" in capsys.readouterr().out
    assert {p.name for p in out.iterdir()} == {"report.md", *FIGURES.values()}
    with pytest.raises(SystemExit) as exc:
        cli.main(["--json", "x.json", "--namespace", "/wrist", "--output", str(out)])
    assert exc.value.code == 2


def test_cli_process_fails_in_one_line(tmp_path):
    bag = tmp_path / "broken"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: {version: 9}\n")
    (bag / "broken_0.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 40)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(SRC), *filter(None, [os.environ.get("PYTHONPATH")])]))
    proc = subprocess.run([sys.executable, "-m", "pneumatic_joint_bringup.report", "--bag",
                           str(bag), "--output", str(tmp_path / "out")],
                          capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("report: error: ") and proc.stderr.count("\n") == 1, \
        proc.stderr
