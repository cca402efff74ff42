"""autotrans: open-world transport for a mobile manipulator, in simulation.

The task planner is a set of behaviour trees (BehaviorTree.CPP v4 XML in ``trees/``, run on
py_trees); their leaves call skills that run against the robot's ports (``autotrans.interfaces``),
which a PyBullet world implements.
"""

__version__ = "0.1.0"
