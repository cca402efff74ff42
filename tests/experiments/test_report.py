"""The campaign report from a hand-written results.jsonl: every number checked against a value worked out by hand."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from autotrans.cli import main
from autotrans.experiments.report import PAPER_TABLE_I, write_report


def metrics(**parts) -> dict:
    base = {
        "tree": "CollectAll",
        "objects": "garbage",
        "seed": 0,
        "status": "SUCCESS",
        "task": {"objects_total": 0, "in_bin": 0, "in_basket": 0, "left_at_pick": 0, "elsewhere": 0, "success": False},
        "navigation": {"pick": {}, "drop": {}, "goals": []},
        "grasping": {"pick": {}, "drop": {}, "classes": {}},
        "stage_times_s": {"pick": {}, "drop": {}},
        "sim_time_s": 0.0,
        "wall_time_s": 1.0,
    }
    base.update(parts)
    return base


def goal(stage: str, plans: int, reached: bool = True) -> dict:
    return {
        "stage": stage,
        "goal": [0.0, 0.0, 0.0],
        "reached": reached,
        "plans": plans,
        "reasons": [],
        "sim_time_s": 1.0,
    }


RECORDS = [
    {
        "trial": "garbage-000",
        "set": "garbage",
        "index": 0,
        "seed": 11,
        "tree": "CollectAll",
        "places": {"pick": [30.0, 10.0], "drop": [45.0, 8.0], "start": [10.0, 8.0, 0.0]},
        "status": "SUCCESS",
        "reason": "the tree returned SUCCESS",
        "folder": "trials/garbage-000",
        "wall_time_s": 70.0,
        "errors": [],
        "metrics": metrics(
            task={
                "objects_total": 15,
                "in_bin": 15,
                "in_basket": 0,
                "left_at_pick": 0,
                "elsewhere": 0,
                "success": True,
            },
            navigation={
                "pick": {"goals": 1, "reached": 1, "plans": 1},
                "drop": {"goals": 1, "reached": 1, "plans": 2},
                "goals": [goal("pick", 1), goal("drop", 2)],
            },
            grasping={
                "pick": {"attempts": 16, "successes": 15},
                "drop": {"attempts": 15, "successes": 15},
                "classes": {"success": 30, "no_grip": 1},
            },
            stage_times_s={
                "pick": {"register": [3.0, 4.0], "calculate": [10.0], "execute": [], "navigate": [90.0]},
                "drop": {"register": [], "calculate": [], "execute": [], "navigate": [130.0]},
            },
            stage_compute_s={
                "pick": {"register": [0.5, 1.5], "calculate": [2.0], "execute": [], "navigate": [6.0]},
                "drop": {"register": [], "calculate": [], "execute": [], "navigate": [8.0]},
            },
            sim_time_s=800.0,
        ),
    },
    {
        "trial": "garbage-001",
        "set": "garbage",
        "index": 1,
        "seed": 12,
        "tree": "CollectAll",
        "places": {"pick": [20.0, 10.0], "drop": [40.0, 6.0], "start": [8.0, 8.0, 1.0]},
        "status": "CRASHED",
        "reason": "the worker process died (killed by signal 9) during the trial",
        "folder": "trials/garbage-001",
        "wall_time_s": 5.0,
    },
    {
        "trial": "bags-000",
        "set": "bags",
        "index": 0,
        "seed": 13,
        "tree": "CollectOneByOne",
        "places": {"pick": [25.0, 12.0], "drop": [50.0, 5.0], "start": [6.0, 8.0, 0.0]},
        "status": "FAILURE",
        "reason": "the tree returned FAILURE",
        "folder": "trials/bags-000",
        "wall_time_s": 90.0,
        "errors": [{"node": "pick", "error_name": "NO_GRASP_FOUND", "error_code": 3, "error_msg": "none"}],
        "metrics": metrics(
            task={"objects_total": 3, "in_bin": 2, "in_basket": 0, "left_at_pick": 1, "elsewhere": 0, "success": False},
            navigation={
                "pick": {"goals": 3, "reached": 3, "plans": 4},
                "drop": {"goals": 2, "reached": 2, "plans": 2},
                "goals": [goal("pick", 1), goal("pick", 2), goal("pick", 1), goal("drop", 1), goal("drop", 1)],
            },
            grasping={
                "pick": {"attempts": 3, "successes": 2},
                "drop": {"attempts": 2, "successes": 2},
                "classes": {"success": 4, "slip_while_lifting": 1},
            },
            stage_times_s={
                "pick": {"register": [5.0], "calculate": [], "execute": [], "navigate": []},
                "drop": {"register": [], "calculate": [], "execute": [], "navigate": []},
            },
            sim_time_s=300.0,
        ),
    },
]


@pytest.fixture
def campaign_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "campaign"
    folder.mkdir()
    lines = [json.dumps(record) for record in RECORDS]
    # A resumed campaign never repeats a trial; a broken last line (a killed driver) is left out.
    (folder / "results.jsonl").write_text("\n".join(lines) + '\n{"trial": "tools-0')
    return folder


def rows(path: Path) -> list[list[str]]:
    with open(path, newline="") as stream:
        return list(csv.reader(stream))


def test_table_one_counts_by_hand(campaign_folder):
    report = write_report(campaign_folder)
    table = rows(report / "table1.csv")
    assert table[0] == ["set", "source", "trials", "no metrics", "P-Nav", "P-Grasp", "D-Nav", "D-Grasp", "Task"]
    by_label = {(row[0], row[1]): row[2:] for row in table[1:]}
    # bags: one trial; 3 pick goals in 4 plans, 2 of 3 pick grasps, the task failed.
    assert by_label[("bags (CollectOneByOne)", "ours")] == [
        "1",
        "0",
        "3/4 (75%)",
        "2/3 (67%)",
        "2/2 (100%)",
        "2/2 (100%)",
        "0/1 (0%)",
    ]
    # garbage: two trials, one crashed without metrics (a failed task, nothing in the other cells).
    assert by_label[("garbage (CollectAll)", "ours")] == [
        "2",
        "1",
        "1/1 (100%)",
        "15/16 (94%)",
        "1/2 (50%)",
        "15/15 (100%)",
        "1/2 (50%)",
    ]
    assert by_label[("bags (one by one)", "paper")] == [
        "5",
        "",
        "20/23 (87%)",
        "15/19 (79%)",
        "15/15 (100%)",
        "15/15 (100%)",
        "5/5 (100%)",
    ]
    # grasping: the mean of the four grasp cells, (15/16 + 15/15 + 2/3 + 2/2) / 4 = 0.9010;
    # navigation: the mean over the 7 goals of 1/plans, (1 + 1/2 + 1 + 1/2 + 1 + 1 + 1) / 7 = 0.8571; task 1/3.
    assert by_label[("overall grasping", "ours")][2] == "90.1%"
    assert by_label[("overall navigation", "ours")][2] == "85.7%"
    assert by_label[("overall task", "ours")][2] == "33.3%"
    assert by_label[("overall grasping", "paper")][2] == "80.8%"
    assert ("tools (CollectAll)", "ours") not in by_label  # the cut line is no trial


def test_table_two_and_the_failure_breakdown_by_hand(campaign_folder):
    report = write_report(campaign_folder)
    table = {row[0]: row[1:] for row in rows(report / "table2.csv")[1:]}
    # pick registration: 3.0, 4.0 and 5.0 s -> mean 4.00, sample sd 1.00.
    # Columns: pick simulated, pick computing, pick paper, drop simulated, drop computing, drop paper. The bags
    # trial has no computing times: that column holds the garbage trial's two only.
    assert table["Register cloud"] == [
        "4.00 +- 1.00 s (n=3)",
        "1.00 +- 0.71 s (n=2)",
        "3.78 +- 0.21 s",
        "-",
        "-",
        "33.20 +- 9.00 s",
    ]
    assert table["Navigate to point"] == [
        "90.00 +- 0.00 s (n=1)",
        "6.00 +- 0.00 s (n=1)",
        "98.18 +- 25.73 s",
        "130.00 +- 0.00 s (n=1)",
        "8.00 +- 0.00 s (n=1)",
        "137.86 +- 39.49 s",
    ]
    assert table["Execute grasp"][0] == "-"
    # one object moved per 800/15 = 53.33 s and 300/2 = 150 s (simulated): mean 101.7 s.
    assert table["Moving one object (mean)"][:4] == ["101.7 s", "", "118 s", ""]
    failures = rows(report / "failures.csv")
    assert failures[0] == ["cause", "bags", "garbage", "total"]
    counts = {row[0]: row[1:] for row in failures[1:]}
    assert counts == {
        "error code: NO_GRASP_FOUND": ["1", "0", "1"],
        "grasp: no grip / poor grip": ["0", "1", "1"],
        "grasp: slip while lifting": ["1", "0", "1"],
        "navigation needed a new plan (drop point)": ["0", "1", "1"],
        "navigation needed a new plan (pick point)": ["1", "0", "1"],
        "objects left (undetected) at the pick point": ["1", "0", "1"],
        "trial: crashed (no metrics)": ["0", "1", "1"],
        "trial: the tree failed": ["1", "0", "1"],
    }
    summary = json.loads((report / "summary.json").read_text())
    assert summary["sets"]["garbage"]["Task"] == [1, 2] and summary["sets"]["bags"]["P-Nav"] == [3, 4]


def test_the_report_command_writes_markdown_csv_and_plots(campaign_folder, capsys):
    assert main(["report", str(campaign_folder)]) == 0
    out = capsys.readouterr().out
    for name in ("P-Nav", "P-Grasp", "D-Nav", "D-Grasp", "Task", "Register cloud", "Failures by cause"):
        assert name in out
    report = campaign_folder / "report"
    for picture in ("success.png", "stage_times.png", "places.png"):
        assert (report / picture).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (report / "report.md").read_text()
    assert "| garbage (CollectAll) | ours | 2 | 1 |" in text and "![pick and drop points](places.png)" in text
    # The loops' expected NO_OBJECTS are explained below the failures, not only counted.
    failures = text.split("## Failures by cause")[1]
    assert "ends the loops once the basket or the pick area is empty" in failures.split("## Plots")[0]
    assert set(PAPER_TABLE_I) == {"bags", "garbage", "tools", "fruits"}


def test_a_folder_without_results_is_refused_with_one_line(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "no results.jsonl" in err
