"""Experiment campaigns: the paper's protocol over sets, in worker processes or Ray, resumable, refusing bad input.

The trials run a cheap tree (``timing_demo``, through the ``[experiment]`` trees) in the real world at the
campaign's places, so a trial takes about a second.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from autotrans import config_loading
from autotrans.cli import main
from autotrans.experiments import backends
from autotrans.experiments.campaign import (
    CAMPAIGN_FILE,
    PAPER_SETS,
    RESULTS_FILE,
    CampaignSpec,
    campaign_parameters,
    plan_trials,
    read_results,
    run_campaign,
    trial_seed,
)
from autotrans.experiments.places import PlaceSampler

REPO = Path(__file__).resolve().parents[2]
CHEAP = [f"experiment.tree_{name}=timing_demo" for name in PAPER_SETS]
CHEAP_OPTIONS = [option for setting in CHEAP for option in ("--set", setting)]


def cheap_config(*extra: str):
    return config_loading.load(None, [*CHEAP, *extra])


def comparable(records: list[dict]) -> list[dict]:
    """The records by trial, without wall-clock fields."""
    out = []
    for record in sorted(records, key=lambda r: r["trial"]):
        record = {key: value for key, value in record.items() if key != "wall_time_s"}
        if "metrics" in record:
            record["metrics"] = {key: value for key, value in record["metrics"].items() if key != "wall_time_s"}
        out.append(record)
    return out


def campaign(out: Path, workers: int = 1, backend: str = "local", **options) -> CampaignSpec:
    values = {"sets": ("bags", "fruits"), "trials": 2, "seed": 3, **options}
    return CampaignSpec(out, cheap_config(), workers=workers, backend=backend, progress=False, **values)


@pytest.fixture(scope="module")
def one_worker_folder(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("one") / "campaign"
    summary = run_campaign(campaign(out, workers=1), report=False)
    assert summary.total == 4 and summary.ran == 4 and summary.skipped == 0
    return out


@pytest.fixture
def one_worker(one_worker_folder) -> list[dict]:
    return read_results(one_worker_folder / RESULTS_FILE)


@pytest.mark.slow
def test_each_trial_runs_at_its_own_checked_places_and_is_recorded_with_them(one_worker, one_worker_folder, tmp_path):
    assert [r["trial"] for r in comparable(one_worker)] == ["bags-000", "bags-001", "fruits-000", "fruits-001"]
    sampler = PlaceSampler(cheap_config())
    for record in one_worker:
        assert record["status"] == "SUCCESS" and record["tree"] == "timing_demo"
        assert record["seed"] == trial_seed(3, record["set"], record["index"])
        places = record["places"]
        planned = {p.trial_id: p for p in plan_trials(campaign(tmp_path / "x"), sampler)}[record["trial"]]
        assert planned.places.as_dict() == places and not sampler.check(planned.places)
    for record in one_worker:
        assert record["folder"] == f"trials/{record['trial']}"
        assert (one_worker_folder / record["folder"] / "result.json").is_file()
    seeds = {r["seed"] for r in one_worker}
    picks = {tuple(r["places"]["pick"]) for r in one_worker}
    assert len(seeds) == 4 and len(picks) == 4


@pytest.mark.slow
def test_the_same_seed_gives_the_same_results_with_one_and_two_workers(one_worker, tmp_path):
    out = tmp_path / "two"
    run_campaign(campaign(out, workers=2), report=False)
    assert comparable(read_results(out / RESULTS_FILE)) == comparable(one_worker)
    trial = json.loads((out / "trials" / "fruits-001" / "result.json").read_text())
    record = next(r for r in one_worker if r["trial"] == "fruits-001")
    assert trial["seed"] == record["seed"] and trial["trial"]["objects"] == "fruits"
    assert trial["trial"]["pick"] == record["places"]["pick"]  # with the heading the robot works at
    assert trial["trial"]["drop"] == record["places"]["drop"]
    assert trial["trial"]["start"] == record["places"]["start"] and trial["world"]["name"] == "dock"


@pytest.mark.slow
@pytest.mark.skipif(not backends.ray_available(), reason="ray is not installed (pip install -e '.[ray]')")
def test_a_local_ray_gives_the_same_results_as_local_processes(one_worker, tmp_path):
    out = tmp_path / "ray"
    summary = run_campaign(campaign(out, workers=2, backend="ray"), report=False)
    assert summary.ran == 4
    assert comparable(read_results(out / RESULTS_FILE)) == comparable(one_worker)


@pytest.mark.slow
def test_a_trial_that_dies_raises_or_overruns_is_recorded_and_the_campaign_goes_on(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(Path(__file__).parent))  # spawned workers get the parent's sys.path
    import campaign_fakes

    # The budget leaves the real garbage trial (about 1 s alone) room on a loaded machine.
    config = cheap_config("experiment.trial_budget_s=10")
    spec = CampaignSpec(tmp_path / "c", config, sets=("fruits", "garbage", "tools", "bags"), trials=1, progress=False)
    summary = run_campaign(spec, execute=campaign_fakes.misbehave_by_set)
    by_set = {r["set"]: r for r in read_results(tmp_path / "c" / RESULTS_FILE)}
    assert by_set["fruits"]["status"] == "CRASHED"
    assert by_set["fruits"]["reason"] == "the worker process died (exit status 3) during the trial"
    assert by_set["garbage"]["status"] == "SUCCESS"
    assert by_set["tools"]["status"] == "OVER_BUDGET" and "wall-clock budget of 10 s" in by_set["tools"]["reason"]
    assert by_set["tools"]["wall_time_s"] >= 10.0
    assert by_set["bags"]["status"] == "CRASHED" and by_set["bags"]["reason"].startswith(
        "RuntimeError: a bug in a leaf"
    )
    assert summary.statuses == {"CRASHED": 2, "OVER_BUDGET": 1, "SUCCESS": 1}
    failures = (summary.report / "failures.csv").read_text().splitlines()
    assert failures[0] == "cause,bags,garbage,tools,fruits,total"
    assert "trial: crashed (no metrics),1,0,0,1,2" in failures
    assert "trial: over the wall-clock budget (no metrics),0,0,1,0,1" in failures


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(child) for child in path.read_text().split()] if path.exists() else []


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.slow
def test_a_campaign_killed_midway_resumes_without_losing_or_repeating_a_trial(tmp_path):
    out = tmp_path / "killed"
    command = [sys.executable, "-m", "autotrans", *CHEAP_OPTIONS, "experiment", "--sets", "bags,fruits"]
    command += ["--trials", "2", "--seed", "5", "--workers", "1", "--out", str(out), "--no-progress"]
    process = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    results = out / RESULTS_FILE
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if results.exists() and len(results.read_text().splitlines()) >= 2:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the campaign recorded no two trials within 120 s")
        workers = _children(process.pid)
        process.send_signal(signal.SIGKILL)
        process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    before = read_results(results)
    assert 2 <= len(before) < 4
    # The workers end themselves once their driver is gone, so no trial of the killed run goes on.
    deadline = time.monotonic() + 15
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(pid) for pid in workers)
    resumed = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"4 trials ({len(before)} already recorded, {4 - len(before)} run now)" in resumed.stdout
    after = read_results(results)
    ids = [r["trial"] for r in after]
    assert sorted(ids) == [f"{s}-{i:03d}" for s in ("bags", "fruits") for i in range(2)]  # none lost, none twice
    assert after[: len(before)] == before  # the recorded lines stayed as they were
    assert all(r["status"] == "SUCCESS" for r in after)
    planned = {p.trial_id: p for p in plan_trials(CampaignSpec(out, cheap_config(), ("bags", "fruits"), 2, 5))}
    assert all(planned[r["trial"]].places.as_dict() == r["places"] for r in after)
    assert (out / "report" / "table1.md").exists()


@pytest.mark.slow
def test_ctrl_c_stops_the_campaign_cleanly_with_every_finished_trial_recorded(tmp_path, interruptible_children):
    out = tmp_path / "stopped"
    command = [sys.executable, "-m", "autotrans", *CHEAP_OPTIONS, "experiment", "--sets", "bags", "--trials", "4"]
    process = subprocess.Popen(
        [*command, "--out", str(out), "--no-progress"],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    results = out / RESULTS_FILE
    try:
        deadline = time.monotonic() + 120
        while not (results.exists() and results.read_text().strip()) and time.monotonic() < deadline:
            time.sleep(0.05)
        workers = _children(process.pid)
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, stderr
    assert stderr.strip() == "autotrans: interrupted"
    assert "trials recorded in" in stdout and "run the same command to resume" in stdout
    assert 1 <= len(read_results(results)) < 4
    # The workers (and multiprocessing's resource tracker) end within moments of the driver; none lingers.
    deadline = time.monotonic() + 10.0
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(pid) for pid in workers if pid != process.pid)


def test_the_trial_seed_depends_only_on_the_campaign_seed_the_set_and_the_index():
    assert trial_seed(0, "bags", 0) == trial_seed(0, "bags", 0)
    seeds = {trial_seed(seed, name, index) for seed in (0, 1) for name in PAPER_SETS for index in range(5)}
    assert len(seeds) == 40 and all(0 <= seed < 2**31 for seed in seeds)


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--sets", "garbage,rocks"], "unknown object set rocks"),
        (["--sets", "garbage,garbage"], "named twice"),
        (["--trials", "0"], "--trials 0: give 1 or more trials per set"),
        (["--workers", "0"], "--workers 0: give 1 or more workers"),
        (["--address", "ray://head:10001"], "use it with --backend ray"),
        (["--set", "experiment.tree_tools=no_such_tree"], "no_such_tree"),
    ],
)
def test_bad_input_is_refused_with_one_line_and_exit_2_before_anything_is_written(capsys, tmp_path, arguments, message):
    out = tmp_path / "campaign"
    code, _, err = run_cli(capsys, *CHEAP_OPTIONS, "experiment", "--out", str(out), *arguments)
    assert code == 2 and len(err.strip().splitlines()) == 1 and message in err, err
    assert not out.exists()


def test_a_folder_holding_a_different_campaign_is_refused_with_one_line(capsys, tmp_path):
    out = tmp_path / "campaign"
    out.mkdir()
    other = CampaignSpec(out, cheap_config(), ("garbage",), 2, seed=1)
    (out / CAMPAIGN_FILE).write_text(json.dumps(campaign_parameters(other, config_loading.to_toml(other.config))))
    (out / RESULTS_FILE).write_text("")
    code, _, err = run_cli(
        capsys, *CHEAP_OPTIONS, "experiment", "--out", str(out), "--sets", "garbage", "--trials", "3"
    )
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "holds a different campaign (its seed, trials differ from these)" in err
    code, _, err = run_cli(capsys, "experiment", "--out", str(out), "--sets", "garbage", "--trials", "2", "--seed", "1")
    assert code == 2 and "its configuration, trees differ" in err
    assert sorted(p.name for p in out.iterdir()) == [CAMPAIGN_FILE, RESULTS_FILE]  # nothing added


def test_a_folder_of_other_files_is_refused(capsys, tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    code, _, err = run_cli(capsys, *CHEAP_OPTIONS, "experiment", "--out", str(tmp_path), "--trials", "1")
    assert code == 2 and "holds files but no campaign.json" in err and len(err.strip().splitlines()) == 1


def test_the_ray_backend_without_ray_names_the_extra(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(backends, "ray_available", lambda: False)
    code, _, err = run_cli(capsys, *CHEAP_OPTIONS, "experiment", "--out", str(tmp_path / "c"), "--backend", "ray")
    assert code == 2 and err.strip() == f"autotrans: {backends.RAY_MISSING}"
    assert not (tmp_path / "c").exists()


def test_a_results_file_cut_mid_line_loses_only_that_line(tmp_path):
    from autotrans.experiments.campaign import ResultsFile

    path = tmp_path / RESULTS_FILE
    path.write_text(json.dumps({"trial": "bags-000"}) + "\n" + '{"trial": "bags-0')
    assert [r["trial"] for r in read_results(path)] == ["bags-000"]
    results = ResultsFile(path)
    results.append({"trial": "bags-001"})
    results.close()
    assert [r["trial"] for r in read_results(path)] == ["bags-000", "bags-001"]
    assert path.read_text().count("\n") == 2


def test_places_follow_the_world_and_the_map(tmp_path):
    import numpy as np

    from autotrans.experiments.places import TrialPlaces
    from autotrans.interfaces import Pose2D

    sampler = PlaceSampler(cheap_config())
    good = sampler.draw(np.random.default_rng(0))
    assert sampler.check(good) == []
    inside_building = TrialPlaces((10.0, 27.0, 0.0), good.drop, good.start)  # building_west's centre
    assert any("no room for the pile" in problem for problem in sampler.check(inside_building))
    on_the_pile = TrialPlaces(good.pick, good.drop, Pose2D(good.pick[0], good.pick[1], 0.0))
    assert "start too near the pile" in sampler.check(on_the_pile)
    same_place = TrialPlaces(good.pick, good.pick, good.start)
    assert any("apart, outside the experiment's limits" in problem for problem in sampler.check(same_place))
    cramped = PlaceSampler(cheap_config("experiment.place_margin=30", "experiment.place_tries=5"))
    with pytest.raises(Exception, match="no free places"):
        cramped.draw(np.random.default_rng(0))
