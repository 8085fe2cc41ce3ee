"""Old home of the disk scene cache: an alias of :mod:`dcm_gym.planning.scene_cache`."""

import sys

from dcm_gym.planning import scene_cache as _scene_cache

sys.modules[__name__] = _scene_cache
