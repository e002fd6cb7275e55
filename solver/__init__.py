"""seedsim's DEM engine for 2D superellipse seeds (numpy and numba only)."""
