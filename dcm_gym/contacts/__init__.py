"""Contacts, stances, robot model, wrench cones, piqp wrench QP (34), feasibility (Section V).

Public names: :class:`Contact`, :class:`Stance`, :class:`RobotModel`, :func:`com_wrench`,
:class:`WrenchFeasibility` (``distribute``, ``dynamically_feasible``, ``kinematically_feasible``,
``feasible`` and the ``*_batch`` variants), the grasp map :func:`grasp_matrix` of eq. (33) and
the cone helpers of :mod:`dcm_gym.contacts.cones`.
"""

from __future__ import annotations

from dcm_gym.contacts.cones import (
    contact_wrench_faces,
    contact_wrench_generators,
    friction_pyramid_faces,
    rectangle_wrench_cone_faces,
)
from dcm_gym.contacts.contact import CONTACT_KINDS, Contact, Stance, rotation_from_normal
from dcm_gym.contacts.feasibility import BACKENDS, WrenchDistribution, WrenchFeasibility
from dcm_gym.contacts.grasp import contact_grasp_matrix, grasp_matrix, skew
from dcm_gym.contacts.robot import DEFAULT_REACH, RobotModel
from dcm_gym.contacts.wrench import com_wrench

__all__ = [
    "BACKENDS",
    "CONTACT_KINDS",
    "DEFAULT_REACH",
    "Contact",
    "RobotModel",
    "Stance",
    "WrenchDistribution",
    "WrenchFeasibility",
    "com_wrench",
    "contact_grasp_matrix",
    "contact_wrench_faces",
    "contact_wrench_generators",
    "friction_pyramid_faces",
    "grasp_matrix",
    "rectangle_wrench_cone_faces",
    "rotation_from_normal",
    "skew",
]
