"""Plans in other tools' formats: ROS 2 bags (:mod:`tamp_chairs.export.rosbag`).

``rosbags`` is imported inside the functions that write."""

from tamp_chairs.export.rosbag import EXPORT_GROUPS, STORAGES, BagSummary, export_rosbag

__all__ = ["EXPORT_GROUPS", "STORAGES", "BagSummary", "export_rosbag"]
