"""In the world: an apple from the basket into the default 0.9 m bin, whose top the fixed cameras do not see."""

from __future__ import annotations

import numpy as np
import pytest
from test_pick_place import (
    CONFIG,
    detect_in_basket,
    hand_view,
    in_base,
    move_arm,
    node,
    place,
    resources,
    run_node,
    spec_of,
    top_down_grasp,
)

from autotrans.sim.session import open_session
from autotrans.skills.manipulation.attempts import AttemptLog
from autotrans.testing import S, read_blackboard, seed_blackboard, tick


@pytest.mark.slow
def test_an_apple_goes_from_the_basket_into_the_default_bin_placed_by_its_shape():
    assert CONFIG.scene.bin_size[2] == pytest.approx(0.9)  # seen by the 0.95 m fixed cameras only to 0.715 m
    with open_session(CONFIG, 0, object_set="fruits", robot_at="drop") as session:
        basket = CONFIG.robot.basket_xy
        deck = CONFIG.robot.base_size[2]
        apple_spec = spec_of("apple_1")
        apple = place(session, "apple_1", (basket[0], basket[1], deck + apple_spec.extents[2] / 2.0 + 0.01))
        log = AttemptLog()
        given = resources(session, log)
        hand_view(session, given)
        assert detect_in_basket(session, given) == S, read_blackboard("msg")
        move_arm(session, given, np.array(CONFIG.arm.home))

        top = in_base(session, apple)[:3, 3] + [0.0, 0.0, apple_spec.extents[2] / 2.0]
        seed_blackboard({"grasp": top_down_grasp(top, apple_spec.extents[1], bite=apple_spec.extents[2] / 2.0)})
        grasper = node(session, "ExecuteGrasp", given, grasp="{grasp}", source="basket", attempt="{attempt}")
        assert run_node(session, grasper) == S, read_blackboard("msg")
        assert run_node(session, node(session, "CheckHandState", given)) == S, read_blackboard("msg")
        assert tick(node(session, "RegisterCloud", given, cloud="{cloud}")) == S
        compute = node(
            session,
            "ComputeDropPoint",
            given,
            target="bin",
            cloud="{cloud}",
            grasp="{grasp}",
            grasped_in="{basket_cloud}",
            source="basket",
            pose="{drop}",
        )
        assert tick(compute) == S, read_blackboard("msg")
        drop = read_blackboard("drop")
        assert not drop.default and drop.flanges is not None
        # The rim is out of the cameras' view: the hand goes at the default height, 0.30 m over the real rim.
        assert "near half only" in drop.reason and drop.container.rim == pytest.approx(0.9, abs=0.01)
        assert drop.position[2] == pytest.approx(CONFIG.drop_point.bin_default_position[2])
        dropper = node(session, "DropAt", given, pose="{drop}", cloud="{cloud}", container="bin", attempt="{attempt}")
        assert run_node(session, dropper) == S, read_blackboard("msg")
        session.world.step_for(1.5)
        assert "apple_1" in session.scene.in_bin(), in_base(session, apple)[:3, 3]
        assert read_blackboard("attempt") == "success"
