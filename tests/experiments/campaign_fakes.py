"""Trial executors for campaign tests, importable by spawned worker processes (the test puts this folder on sys.path).

Each wraps the real executor and misbehaves for one object set, so the pool's handling of a trial that dies,
raises or overruns is tested with real processes.
"""

from __future__ import annotations

import dataclasses
import os
import time

from autotrans.experiments.backends import execute_trial
from autotrans.experiments.trial import TrialSpec


def misbehave_by_set(spec: TrialSpec):
    """fruits: the worker process dies; tools: runs past any budget; bags: raises; garbage: a real trial (no world)."""
    if spec.objects == "fruits":
        os._exit(3)
    if spec.objects == "tools":
        time.sleep(120)
    if spec.objects == "bags":
        raise RuntimeError("a bug in a leaf")
    # The real trial, without the world, to keep the test fast: the pool went on after the crash.
    return execute_trial(dataclasses.replace(spec, objects=None, pick=None, drop=None, start="auto"))
