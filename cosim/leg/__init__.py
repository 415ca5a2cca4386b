"""The leg: its description (lengths, joint limits, start angles), kinematics, symbolic derivation and foot paths.

:class:`Leg` and the study's leg are defined in :mod:`cosim.leg.description`.
"""

from cosim.leg.description import DEFAULT_JOINT_LIMITS, STUDY_LEG, STUDY_LENGTHS, Leg, joint_limits, lengths_of

__all__ = ["DEFAULT_JOINT_LIMITS", "STUDY_LEG", "STUDY_LENGTHS", "Leg", "joint_limits", "lengths_of"]
