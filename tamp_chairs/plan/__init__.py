"""Plans: symbolic actions over one timed trajectory, with a JSON round trip.

The trajectory is stored column-wise: time ``t`` [s], base pose ``base`` (x [m], y [m], yaw
[rad]), the id of the ``held`` chair (or null) and its pose ``held_pose``, and optionally the
``joints`` of the arms, waist and lift (names in ``joint_names``).  Each action names the slice
``[start, end]`` (inclusive sample indices) of the trajectory it covers.

The format is published as a JSON Schema (draft 2020-12) and checked on load; see
:mod:`tamp_chairs.plan.schema`.  The modules: :mod:`~tamp_chairs.plan.model` (the data and its
JSON round trip), :mod:`~tamp_chairs.plan.schema` (the published format),
:mod:`~tamp_chairs.plan.builder` (timed motions appended to a plan) and
:mod:`~tamp_chairs.plan.saved` (a saved plan with its domain).  Each names its public names in
its ``__all__``, and this package publishes them all.
"""

from tamp_chairs.plan import builder, model, saved, schema
from tamp_chairs.plan.builder import *  # noqa: F403
from tamp_chairs.plan.model import *  # noqa: F403
from tamp_chairs.plan.saved import *  # noqa: F403
from tamp_chairs.plan.schema import *  # noqa: F403

__all__: list[str] = []
__all__ += model.__all__
__all__ += schema.__all__
__all__ += builder.__all__
__all__ += saved.__all__
