"""Beside the solver: plots and the Meshcat animation read results, they never drive them."""
