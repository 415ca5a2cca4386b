"""FMI: the FMU driver over fmpy, the leg FMU's variable names and start values, its body parameters,
interface tables and linearisation.
"""
