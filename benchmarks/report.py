"""What every benchmark writes beside its table: the results with the machine they ran on, atomically."""

from __future__ import annotations

import os
import platform
from pathlib import Path
from typing import Any

from autotrans.files import write_json_atomic

RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> dict[str, Any]:
    """The machine and its load, so numbers from different runs can be told apart."""
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
        "load_average": os.getloadavg(),
    }


def write(name: str, data: dict[str, Any]) -> Path:
    """Write ``{"machine": ..., **data}`` to benchmarks/results/<name>.json and return the path."""
    target = write_json_atomic(RESULTS / f"{name}.json", {"machine": machine(), **data})
    print(f"wrote {target}")
    return target
