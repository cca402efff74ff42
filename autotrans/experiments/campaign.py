"""An experiment campaign: the paper's protocol over object sets, trials in parallel, resumable.

For every object set and trial index a campaign makes one :class:`~autotrans.experiments.trial.TrialSpec`:
the set's tree (``experiment.tree_<set>``; the paper: bags one by one, the other sets all at once), a
trial seed derived from the campaign seed, the set and the index, and the pile, the bin and the robot's
start at random free places drawn from that seed (:mod:`autotrans.experiments.places`). So a trial's
result depends on nothing but the campaign's parameters: not on the number of workers, the backend or
the order trials finish in.

The output folder holds::

    campaign.json   the campaign's parameters (sets, trials, seed, trees, the configuration's digest)
    config.toml     the whole configuration the trials ran with
    results.jsonl   one JSON line per finished trial, appended (and flushed to disk) as each finishes
    trials/<id>/    each trial's run folder (tree.dot, trace.jsonl, result.json, metrics.json, ...)
    report/         Table I, Table II, the failure breakdown and the plots (:mod:`autotrans.experiments.report`)

Running the same campaign again into the same folder skips the trials ``results.jsonl`` holds and runs
the rest; a trial that was running when the campaign was killed has no line, so its folder is cleared
and it runs again: none is lost, none repeated. A different campaign into the same folder is refused.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import zlib
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO, Any

import numpy as np

from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.experiments.backends import Execute, LocalBackend, Outcome, RayBackend, Task, execute_trial
from autotrans.experiments.places import PlaceSampler, TrialPlaces
from autotrans.experiments.trial import TrialSpec
from autotrans.files import check_output_dir, write_atomic, write_json_atomic

#: The paper's object sets (REFERENCE.md, "The paper": Table I), in its order.
PAPER_SETS = ("bags", "garbage", "tools", "fruits")

BACKENDS = ("local", "ray")

CAMPAIGN_FILE, CONFIG_FILE, RESULTS_FILE, TRIALS_DIR, REPORT_DIR = (
    "campaign.json",
    "config.toml",
    "results.jsonl",
    "trials",
    "report",
)

#: campaign.json's layout version: a folder written by another layout is refused, not misread.
CAMPAIGN_FORMAT = 1


@dataclass(frozen=True)
class CampaignSpec:
    """What a campaign runs and where.

    Attributes:
        out: the output folder.
        config: the configuration (``experiment`` names the trees per set and the limits).
        sets: object sets, in order; empty = ``experiment.sets``.
        trials: trials per set; None = ``experiment.trials``.
        seed: the campaign seed, from which every trial's seed and places follow.
        workers: trials at once (local processes, or Ray tasks in flight; None with Ray = the cluster's CPUs).
        backend: ``local`` or ``ray``.
        address: the Ray cluster's address; None = a local Ray started for the campaign.
        progress: show a progress bar on stderr.
    """

    out: Path
    config: Config
    sets: tuple[str, ...] = ()
    trials: int | None = None
    seed: int = 0
    workers: int | None = 1
    backend: str = "local"
    address: str | None = None
    progress: bool = True

    @property
    def set_names(self) -> tuple[str, ...]:
        """The sets this campaign runs."""
        return self.sets or self.config.experiment.sets

    @property
    def trials_per_set(self) -> int:
        """Trials per set."""
        return self.config.experiment.trials if self.trials is None else self.trials


@dataclass(frozen=True)
class PlannedTrial:
    """One trial of a campaign: which, with what seed, where, and its spec."""

    trial_id: str
    object_set: str
    index: int
    seed: int
    tree: str
    places: TrialPlaces
    spec: TrialSpec

    def record(self, outcome: Outcome, out: Path) -> dict[str, Any]:
        """The trial's line of ``results.jsonl``."""
        folder = self.spec.out
        return {
            "trial": self.trial_id,
            "set": self.object_set,
            "index": self.index,
            "seed": self.seed,
            "tree": self.tree,
            "places": self.places.as_dict(),
            "status": outcome.get("status"),
            "reason": outcome.get("reason", ""),
            "folder": str(folder.relative_to(out)) if folder is not None else None,
            "wall_time_s": outcome.get("wall_time_s"),
            **{key: outcome[key] for key in ("metrics", "errors") if key in outcome},
        }


@dataclass(frozen=True)
class CampaignSummary:
    """How a campaign ended.

    Attributes:
        out: the output folder.
        total: trials in the campaign.
        skipped: trials already recorded before this run (resumed).
        ran: trials run now.
        statuses: trials by status, over every recorded trial.
        report: the report's folder, when written.
    """

    out: Path
    total: int
    skipped: int
    ran: int
    statuses: dict[str, int]
    report: Path | None


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C during a campaign: every finished trial is recorded; the same command resumes."""

    def __init__(self, recorded: int, total: int, out: Path) -> None:
        super().__init__(f"interrupted: {recorded} of {total} trials recorded in {out / RESULTS_FILE}")
        self.recorded, self.total, self.out = recorded, total, out


def trial_id(object_set: str, index: int) -> str:
    """A trial's key in ``results.jsonl`` and its folder's name: ``garbage-003``."""
    return f"{object_set}-{index:03d}"


def trial_seed(campaign_seed: int, object_set: str, index: int) -> int:
    """The seed of one trial: a function of the campaign seed, the set and the index only (31 bits)."""
    entropy = [campaign_seed & 0xFFFFFFFF, campaign_seed >> 32 & 0xFFFFFFFF, zlib.crc32(object_set.encode()), index]
    return int(np.random.SeedSequence(entropy).generate_state(1)[0] >> 1)


def set_tree(config: Config, object_set: str) -> str:
    """The tree that runs ``object_set`` (``experiment.tree_<set>``)."""
    experiment = config.experiment
    trees = {
        "bags": experiment.tree_bags,
        "garbage": experiment.tree_garbage,
        "tools": experiment.tree_tools,
        "fruits": experiment.tree_fruits,
    }
    return trees[object_set]


def campaign_parameters(spec: CampaignSpec, config_text: str) -> dict[str, Any]:
    """What makes two campaigns the same campaign (not the workers, the backend or the progress bar)."""
    return {
        "format": CAMPAIGN_FORMAT,
        "sets": list(spec.set_names),
        "trials": spec.trials_per_set,
        "seed": spec.seed,
        "trees": {name: set_tree(spec.config, name) for name in spec.set_names},
        "config_sha256": hashlib.sha256(config_text.encode("utf-8")).hexdigest(),
    }


def check_campaign(spec: CampaignSpec) -> None:
    """Refuse bad parameters before any work.

    Raises:
        InputError: one line per problem.
    """
    problems = []
    unknown = [name for name in spec.set_names if name not in PAPER_SETS]
    if unknown:
        problems.append(f"--sets: unknown object set {', '.join(unknown)}; use some of {','.join(PAPER_SETS)}")
    if not spec.set_names:
        problems.append(f"--sets: name at least one object set of {','.join(PAPER_SETS)}")
    if len(set(spec.set_names)) != len(spec.set_names):
        problems.append("--sets: an object set is named twice; name each once")
    if spec.trials_per_set < 1:
        problems.append(f"--trials {spec.trials_per_set}: give 1 or more trials per set")
    if spec.workers is not None and spec.workers < 1:
        problems.append(f"--workers {spec.workers}: give 1 or more workers")
    if spec.backend not in BACKENDS:
        problems.append(f"--backend {spec.backend}: choose one of {', '.join(BACKENDS)}")
    if spec.address is not None and spec.backend != "ray":
        problems.append("--address names a Ray cluster: use it with --backend ray")
    if problems:
        raise InputError(problems)


def _check_trees(spec: CampaignSpec) -> None:
    """Load each set's tree once, so a bad tree is refused before any trial starts."""
    from autotrans.engine.catalog import resolve
    from autotrans.engine.loader import load

    for tree in {set_tree(spec.config, name) for name in spec.set_names}:
        path, tree_id = resolve(tree, config=spec.config.engine)
        load(path, tree_id, config=spec.config.engine)


def _check_folder(spec: CampaignSpec, parameters: dict[str, Any]) -> bool:
    """Whether the folder already holds this campaign (to resume); False for a new or empty folder.

    Raises:
        InputError: the folder cannot be written, holds another campaign, or holds files but no campaign.
    """
    out = spec.out
    check_output_dir(out, "campaign folder (--out)")
    recorded_file = out / CAMPAIGN_FILE
    if not recorded_file.exists():
        if out.exists() and any(out.iterdir()):
            raise InputError(f"{out}: the folder holds files but no {CAMPAIGN_FILE}; give an empty or new --out")
        return False
    try:
        recorded = json.loads(recorded_file.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise InputError(f"{recorded_file}: unreadable ({error}); use another --out") from None
    if recorded != parameters:
        keys = sorted(key for key in set(parameters) | set(recorded) if recorded.get(key) != parameters.get(key))
        named = ", ".join("configuration" if key == "config_sha256" else key for key in keys)
        raise InputError(
            f"{out} holds a different campaign (its {named} differ from these); give the same parameters "
            "to resume it, or another --out for a new campaign"
        )
    return True


def _write_campaign(out: Path, parameters: dict[str, Any], config_text: str) -> None:
    """Claim a new folder for the campaign: its configuration, then its parameters."""
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / CONFIG_FILE, config_text)
    write_json_atomic(out / CAMPAIGN_FILE, parameters)


def plan_trials(spec: CampaignSpec, sampler: PlaceSampler | None = None) -> list[PlannedTrial]:
    """Every trial of the campaign, in order (set by set), with its seed, places and spec.

    Raises:
        InputError: when the world has no free places for the rules (``experiment``), or the map is missing.
    """
    from autotrans.randomness import RandomStreams

    sampler = sampler or PlaceSampler(spec.config)
    planned = []
    for object_set in spec.set_names:
        tree = set_tree(spec.config, object_set)
        for index in range(spec.trials_per_set):
            name = trial_id(object_set, index)
            seed = trial_seed(spec.seed, object_set, index)
            places = sampler.draw(RandomStreams(seed)("campaign_places"))
            trial = TrialSpec(
                tree=tree,
                config=spec.config,
                seed=seed,
                objects=object_set,
                # With their headings: the robot works facing the pile as it comes from its start, and the bin
                # as it comes from the pile (the places are checked so).
                pick=places.pick,
                drop=places.drop,
                start=places.start,
                out=spec.out / TRIALS_DIR / name,
            )
            planned.append(PlannedTrial(name, object_set, index, seed, tree, places, trial))
    return planned


def read_results(path: Path) -> list[dict[str, Any]]:
    """The records of ``results.jsonl``; a last line cut short (the driver killed while writing) is left out."""
    if not path.exists():
        return []
    records = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            record = json.loads(line)
        except ValueError:
            continue
        if isinstance(record, dict) and "trial" in record:
            records.append(record)
    return records


class ResultsFile:
    """``results.jsonl`` open for appending: one line per finished trial, on disk before the next trial is told."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._cut_partial_line()
        self.stream: IO[str] = open(path, "a", encoding="utf-8")  # noqa: SIM115 - closed by close()

    def _cut_partial_line(self) -> None:
        """Drop a last line without its newline (a write the kill cut short), so the next line starts clean."""
        if not self.path.exists():
            return
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            with open(self.path, "r+b") as stream:
                stream.truncate(data.rfind(b"\n") + 1)

    def append(self, record: dict[str, Any]) -> None:
        """Write one record as one line, flushed and synced."""
        self.stream.write(json.dumps(record, sort_keys=True) + "\n")
        self.stream.flush()
        os.fsync(self.stream.fileno())

    def close(self) -> None:
        self.stream.close()


def _backend(spec: CampaignSpec, execute: Execute) -> LocalBackend | RayBackend:
    budget = spec.config.experiment.trial_budget_s
    if spec.backend == "ray":
        return RayBackend(spec.address, spec.workers, budget, execute)
    return LocalBackend(spec.workers or 1, budget, execute)


class _NoProgress:
    """What the campaign calls on its progress bar, doing nothing (no bar: no tqdm monitor thread either)."""

    def set_postfix_str(self, text: str) -> None:
        """Nothing."""

    def update(self, count: int) -> None:
        """Nothing."""

    def close(self) -> None:
        """Nothing."""


def _progress(spec: CampaignSpec, total: int, done: int) -> Any:
    import importlib

    if not spec.progress:
        return _NoProgress()

    # tqdm ships no type information: through import_module it is Any, as it would be untyped.
    tqdm = importlib.import_module("tqdm").tqdm
    return tqdm(
        total=total,
        initial=done,
        desc="trials",
        unit="trial",
        file=sys.stderr,
        dynamic_ncols=True,
    )


def run_campaign(
    spec: CampaignSpec,
    execute: Execute = execute_trial,
    on_record: Callable[[dict[str, Any]], None] | None = None,
    report: bool = True,
) -> CampaignSummary:
    """Run (or resume) a campaign: every trial not yet in ``results.jsonl``, then the report.

    Args:
        spec: the campaign.
        execute: runs one trial in a worker (a top-level function; the default runs the real trial).
        on_record: called on the driver with each record as it is appended.
        report: write the report when the campaign ends.

    Returns:
        How it ended.

    Raises:
        InputError: for bad parameters, a folder holding another campaign, a tree that does not load, a world
            without free places, or the ray extra missing — before any trial runs.
        CampaignInterrupted: on Ctrl-C, after the workers were stopped; every finished trial is recorded.
    """
    from autotrans import config_loading

    check_campaign(spec)
    if spec.backend == "ray":
        _backend(spec, execute)  # the ray extra checked before any work
    config_text = config_loading.to_toml(spec.config)
    parameters = campaign_parameters(spec, config_text)
    resuming = _check_folder(spec, parameters)
    _check_trees(spec)
    planned = plan_trials(spec)
    if not resuming:
        _write_campaign(spec.out, parameters, config_text)
    results_path = spec.out / RESULTS_FILE
    finished = {record["trial"] for record in read_results(results_path)}
    todo = [trial for trial in planned if trial.trial_id not in finished]
    for trial in todo:
        # A folder without a record is a trial the last run did not finish: it starts again from nothing.
        if trial.spec.out is not None and trial.spec.out.exists():
            shutil.rmtree(trial.spec.out)
    by_id = {trial.trial_id: trial for trial in todo}
    results = ResultsFile(results_path)
    bar = _progress(spec, len(planned), len(planned) - len(todo))
    statuses: Counter[str] = Counter()

    def on_done(task: Task, outcome: Outcome) -> None:
        record = by_id[task.trial_id].record(outcome, spec.out)
        results.append(record)
        statuses[str(record["status"])] += 1
        bar.set_postfix_str(", ".join(f"{status} {count}" for status, count in sorted(statuses.items())))
        bar.update(1)
        if on_record is not None:
            on_record(record)

    try:
        _backend(spec, execute).run([Task(trial.trial_id, trial.spec) for trial in todo], on_done)
    except KeyboardInterrupt:
        raise CampaignInterrupted(len(finished) + sum(statuses.values()), len(planned), spec.out) from None
    finally:
        bar.close()
        results.close()
    everything = Counter(str(record["status"]) for record in read_results(results_path))
    folder = None
    if report:
        from autotrans.experiments.report import write_report

        folder = write_report(spec.out)
    return CampaignSummary(spec.out, len(planned), len(planned) - len(todo), len(todo), dict(everything), folder)


def with_profile(config: Config, profile: str | None) -> Config:
    """``config`` with the disturbance profile ``profile`` (ideal or realistic) when one is given."""
    if profile is None:
        return config
    return replace(config, disturbances=replace(config.disturbances, profile=profile))
