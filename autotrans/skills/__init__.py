"""What the robot can do: numpy/scipy/fcl/trimesh only, on the ports of autotrans.interfaces."""
