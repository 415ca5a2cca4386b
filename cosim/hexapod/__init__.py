"""The hexapod: robot file, gaits, the walk of six leg FMU instances, loads, stability margin, payload search, URDF."""
