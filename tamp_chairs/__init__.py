"""tamp-chairs: task and motion planning for a dual-arm mobile manipulator arranging chairs."""

__version__ = "0.1.0"
