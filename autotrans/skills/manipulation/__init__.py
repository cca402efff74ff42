"""Arm skills: UR10 kinematics, the collision scene and arm motion."""
