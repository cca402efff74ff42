"""Navigation on a prior map: grids, map files, localisation, costmaps, planners, the executive, base readjust."""
