"""Trials and (later) campaigns: a run of a tree is a library call.

``run_trial(TrialSpec(...))`` runs one trial and writes its run folder; the command line and
campaigns both call it.
"""

from autotrans.experiments.trial import TrialInterrupted, TrialResult, TrialSpec, run_trial

__all__ = ["TrialInterrupted", "TrialResult", "TrialSpec", "run_trial"]
