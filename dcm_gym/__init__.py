"""dcm_gym: DCM/CoM trajectories, bounded convex hulls and multi-contact VRP placement.

Implements Mesesan et al., "Convex Properties of Center-of-Mass Trajectories for Locomotion
Based on Divergent Component of Motion", IEEE RA-L 2018. Importing the package registers the
Gymnasium environments (``dcm_gym/VrpPlacement-v0`` and ``dcm_gym/VrpPlacementOneStep-v0``,
the shipped policy's setting; see :mod:`dcm_gym.envs`) without importing Gymnasium itself:
at once if Gymnasium is already imported, else right after it is (an import hook, see
:mod:`dcm_gym._registration`), so ``gymnasium.make("dcm_gym/VrpPlacement-v0")`` works after
``import dcm_gym`` in either order, and the planning layers (``dcm_gym.dcm``, ``.hulls``,
``.contacts``, ``.planning``) load without Gymnasium. ``python -m dcm_gym`` runs the
``dcm-gym`` command line.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from dcm_gym._registration import register_when_gymnasium_loads
from dcm_gym.errors import DcmGymError

try:
    __version__ = version("dcm_gym")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

__all__ = ["DcmGymError", "__version__"]

register_when_gymnasium_loads()
