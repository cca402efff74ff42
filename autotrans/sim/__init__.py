"""The PyBullet world: robot model, sensors, scenes, object sets, disturbances."""
