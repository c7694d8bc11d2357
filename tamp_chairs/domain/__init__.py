"""Rooms: furniture, tables and slots, chairs, the strict YAML loader, layout generators.

The package publishes the ``__all__`` of :mod:`~tamp_chairs.domain.model`,
:mod:`~tamp_chairs.domain.loader`, :mod:`~tamp_chairs.domain.placement` and
:mod:`~tamp_chairs.domain.world`, and the generators' table :data:`LAYOUTS`.
"""

from tamp_chairs.domain import loader, model, placement, world
from tamp_chairs.domain.layouts import LAYOUTS
from tamp_chairs.domain.loader import *  # noqa: F403
from tamp_chairs.domain.model import *  # noqa: F403
from tamp_chairs.domain.placement import *  # noqa: F403
from tamp_chairs.domain.world import *  # noqa: F403

__all__ = ["LAYOUTS"]
__all__ += model.__all__
__all__ += loader.__all__
__all__ += placement.__all__
__all__ += world.__all__
