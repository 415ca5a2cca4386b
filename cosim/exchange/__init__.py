"""Exchange with other tools: the closed loops as SSP files, run in the Ecos and libcosim co-simulation engines."""
