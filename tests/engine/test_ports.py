"""Port types: literal conversion, text defaults, and blackboard strings converted on read."""

from __future__ import annotations

import pytest
from py_trees.common import Status

from autotrans.behaviours.base import Action
from autotrans.behaviours.ports import BOOL, FLOAT, INT, POSE2D, PortError, input_port
from autotrans.interfaces import Pose2D
from autotrans.testing import seed_blackboard


@pytest.mark.parametrize(
    ("port_type", "text", "value"),
    [
        (FLOAT, " 0.25 ", 0.25),
        (FLOAT, "1e3", 1000.0),
        (INT, "-3", -3),
        (BOOL, "TRUE", True),
        (BOOL, "0", False),
        (POSE2D, "1.5;-2;0.3", Pose2D(1.5, -2.0, 0.3)),
        (POSE2D, "1;2", Pose2D(1.0, 2.0, 0.0)),
    ],
)
def test_literals_convert(port_type, text, value):
    assert port_type.convert(text) == value


@pytest.mark.parametrize(
    ("port_type", "text"),
    [(FLOAT, "nan"), (FLOAT, ""), (INT, "2.0"), (BOOL, "yes"), (POSE2D, "1;2;3;4"), (POSE2D, "a;b")],
)
def test_bad_literals_are_refused(port_type, text):
    with pytest.raises(PortError, match=repr(text).replace("(", r"\(")):
        port_type.convert(text)


class _Goal(Action):
    """Test leaf: reads a pose with a text default."""

    PORTS = (input_port("goal", Pose2D, default="1;2;0.5"),)

    def update(self) -> Status:
        self.seen = self.get_input("goal")
        return Status.SUCCESS


def test_a_text_default_converts_like_a_literal_and_blackboard_text_on_read():
    leaf = _Goal("goal", {})
    leaf.tick_once()
    assert leaf.seen == Pose2D(1.0, 2.0, 0.5)
    from autotrans.behaviours.ports import Ref

    seed_blackboard({"g": "3;4;0"})
    bound = _Goal("bound", {"goal": Ref("/g")})
    bound.tick_once()
    assert bound.seen == Pose2D(3.0, 4.0, 0.0)
