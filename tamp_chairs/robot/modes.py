"""The grasp modes of the paper (Sec. IV-B: candidates p1, p2, p3), in one place.

A :class:`GraspMode` knows which hands hold the chair (:attr:`~GraspMode.sides`), how it is
named to people (:attr:`~GraspMode.label`) and the colour it is drawn in
(:attr:`~GraspMode.colour`, the same in the top view, the 3D view and the ``plan.html``
legend).  Plans store a mode as its ``value`` (``two_arm``, ``right``, ``left``), or ``None``
while no chair is held; :data:`FREE_LABEL` and :data:`FREE_COLOUR` stand for ``None``.

No pinocchio here: the domain, the posture layer, the viewers and the plan checks use this
module without loading the robot model.
"""

from __future__ import annotations

import enum

from tamp_chairs.errors import ConfigError

__all__ = ["FREE_COLOUR", "FREE_LABEL", "GraspMode", "css_colour"]


class GraspMode(enum.Enum):
    """How the robot holds a chair: both hands on the backrest (p1), or one hand (p2: the
    right hand, the robot on the chair's left; p3: the left hand, its mirror image)."""

    TWO_ARM = "two_arm"
    RIGHT = "right"
    LEFT = "left"

    @classmethod
    def named(cls, mode: str | GraspMode) -> GraspMode:
        """The mode of name ``mode`` (a mode is returned as it is).

        Raises:
            ConfigError: an unknown name (the message lists the modes).
        """
        if isinstance(mode, GraspMode):
            return mode
        try:
            return cls(mode)
        except ValueError:
            names = ", ".join(m.value for m in cls)
            raise ConfigError(f"unknown grasp mode {mode!r}; expected one of: {names}") from None

    @property
    def sides(self) -> tuple[str, ...]:
        """The hands that hold the chair: ``("left", "right")``, ``("right",)`` or
        ``("left",)``."""
        return _SIDES[self]

    @property
    def one_arm(self) -> bool:
        """Whether only one hand holds the chair."""
        return self is not GraspMode.TWO_ARM

    @property
    def label(self) -> str:
        """The mode in words: ``both arms``, ``right hand``, ``left hand``."""
        return _LABELS[self]

    @property
    def colour(self) -> int:
        """The mode's colour as ``0xRRGGBB`` (meshcat takes it as it is; :func:`css_colour`
        gives ``#rrggbb`` for matplotlib and HTML): matplotlib's ``tab:blue``, ``tab:orange``,
        ``tab:green``."""
        return _COLOURS[self]


_SIDES = {
    GraspMode.TWO_ARM: ("left", "right"),
    GraspMode.RIGHT: ("right",),
    GraspMode.LEFT: ("left",),
}
_LABELS = {
    GraspMode.TWO_ARM: "both arms",
    GraspMode.RIGHT: "right hand",
    GraspMode.LEFT: "left hand",
}
_COLOURS = {GraspMode.TWO_ARM: 0x1F77B4, GraspMode.RIGHT: 0xFF7F0E, GraspMode.LEFT: 0x2CA02C}

#: the words for "no chair held" (mode ``None``)
FREE_LABEL = "no chair"
#: the colour of "no chair held" (``0xRRGGBB``, a mid grey)
FREE_COLOUR = 0x8C8C8C


def css_colour(colour: int) -> str:
    """``0xRRGGBB`` as ``#rrggbb`` (a colour matplotlib and HTML both read)."""
    return f"#{colour:06x}"
