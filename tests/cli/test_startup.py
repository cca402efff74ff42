"""Start-up: what `--version` and `list` import, and Ctrl-C at any moment ending in exit status 130."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from autotrans import cli
from autotrans.cli import main
from autotrans.interrupts import INTERRUPTS

HEAVY = {"scipy", "trimesh", "pybullet", "pybullet_data"}

# Runs the command as the `autotrans` script does and reports the top-level packages it imported.
PROBE = """
import contextlib, io, json, sys
from autotrans.__main__ import entry
sys.argv = ["autotrans", *sys.argv[1:]]
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    code = entry()
print(json.dumps({"code": code, "modules": sorted({name.split(".")[0] for name in sys.modules})}))
"""


def imported_by(*argv: str) -> set[str]:
    done = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, check=True)
    report = json.loads(done.stdout)
    assert report["code"] == 0
    return set(report["modules"])


def test_version_imports_nothing_heavy():
    modules = imported_by("--version")
    assert "autotrans" in modules
    assert not modules & (HEAVY | {"numpy", "py_trees", "fcl", "PIL", "pydot"})


def test_help_and_config_import_no_numerical_library():
    for argv in (["--help"], ["config"]):
        assert not imported_by(*argv) & (HEAVY | {"numpy", "py_trees", "fcl"}), argv


def test_list_imports_neither_scipy_nor_trimesh_nor_pybullet():
    modules = imported_by("list")
    assert "py_trees" in modules  # it did read the trees
    assert not modules & HEAVY


@pytest.mark.skipif(
    signal.getsignal(signal.SIGINT) is not signal.default_int_handler,
    reason="the test process handles SIGINT itself; a real SIGINT would stop the test run",
)
def test_a_ctrl_c_that_something_swallowed_still_ends_in_130(capsys, monkeypatch):
    def swallowing_command(args, config):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)  # the handler raises here
        except BaseException:  # what a careless library (or a weakref callback during an import) does
            pass
        print("finished anyway")
        return 0

    monkeypatch.setattr(cli, "cmd_config", swallowing_command)
    assert main(["config"]) == 130
    out, err = capsys.readouterr()
    assert err == "autotrans: interrupted\n"
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back afterwards
    assert INTERRUPTS.seen


def test_an_ignored_sigint_stays_ignored(capsys, monkeypatch):
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        assert main(["--version"]) == 0
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)
    capsys.readouterr()


def _wait_until_numpy_loads(pid: int, timeout_s: float = 30.0) -> None:
    """Wait until the process has mapped numpy's core library: autotrans' own code is running by then.

    A SIGINT that lands inside Python's own start-up, before any autotrans code runs, prints Python's
    traceback whatever a program does; waiting for this mark keeps the test about autotrans' start-up,
    however loaded the machine is.
    """
    deadline = time.monotonic() + timeout_s
    maps = Path(f"/proc/{pid}/maps")
    while time.monotonic() < deadline:
        try:
            if "_multiarray_umath" in maps.read_text():
                return
        except OSError:
            return  # the process ended (or /proc is absent): the assertions below say what happened
        time.sleep(0.005)


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc to see when the child is running")
@pytest.mark.parametrize("delay_s", [0.0, 0.1, 0.3, 0.6])
def test_ctrl_c_during_start_up_is_one_line_and_130(interruptible_children, tmp_path, delay_s):
    # `sim show` spends its first second importing numpy, PyBullet and building the world.
    command = [sys.executable, "-c", "import sys; from autotrans.__main__ import entry; sys.exit(entry())"]
    process = subprocess.Popen(
        [*command, "sim", "show", "-o", str(tmp_path / "s.png")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_until_numpy_loads(process.pid)
    time.sleep(delay_s)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    # 130, or killed by SIGINT (a shell shows both as 130) when the interrupt lands inside Python's own start-up
    assert process.returncode in (130, -signal.SIGINT), err
    assert err == "autotrans: interrupted\n"
    assert not (tmp_path / "s.png").exists()
