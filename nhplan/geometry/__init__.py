"""Pure planar geometry: polygons and occupancy maps (NumPy only, nothing of the planner)."""
