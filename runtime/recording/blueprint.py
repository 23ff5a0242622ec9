"""The Rerun blueprint of a run.

Left: the 3-D map in ROS's frame conventions (occupancy grid, markers with their visibility
sectors, waypoints, particles coloured by weight, every filter's estimate against the truth,
trajectories, the robot with its camera frustums) above the event log.  Right: the five camera
views (frames with the detected tags outlined and labelled) above the time series: each
filter's spread, ESS and error, the gyro rate and the odometry.

Entity paths (see :mod:`runtime.recording.rerun_logger`) put every filter under its own name
(``map/filters/<name>/...``, ``plots/spread/<name>``, ...), so replay's several filters share
these views side by side without a different blueprint.
"""

from __future__ import annotations

import rerun.blueprint as rrb

MAP = "map"
CAMERAS = "cameras"
EVENTS = "events"
PLOTS = "plots"
SERIES = (
    ("Spread (m)", "spread"),
    ("ESS", "ess"),
    ("Error vs truth (m)", "error"),
    ("Gyro rate (rad/s)", "gyro"),
    ("Odometry speed (m/s)", "odom/speed"),
    ("Odometry heading (rad)", "odom/theta"),
)


def camera_path(i: int) -> str:
    """The camera's image space: its pinhole under the robot, ``map/base_link/camera_<i>``."""
    return f"{MAP}/base_link/camera_{i}/image"


def make_blueprint(camera_indices: list[int]) -> rrb.Blueprint:
    cams = [rrb.Spatial2DView(name=f"Camera {i}", origin=camera_path(i)) for i in camera_indices]
    plots = [rrb.TimeSeriesView(name=title, origin=f"{PLOTS}/{key}") for title, key in SERIES]
    left = rrb.Vertical(
        rrb.Spatial3DView(name="Map", origin=MAP),  # the cameras' frustums on the robot too
        rrb.TextLogView(name="Events", origin=EVENTS),
        row_shares=[3, 1],
    )
    right = rrb.Vertical(
        rrb.Grid(*cams, grid_columns=3, name="Cameras") if cams else rrb.Grid(name="Cameras"),
        rrb.Grid(*plots, grid_columns=3, name="Time series"),
        row_shares=[1, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[3, 2]),
        collapse_panels=False,
    )
