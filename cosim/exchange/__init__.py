"""Exchange with other tools: the closed loop as an SSP file, run in the Ecos co-simulation engine."""
