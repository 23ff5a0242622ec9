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


def map_eye(bounds: tuple[float, float, float, float] | None) -> rrb.EyeControls3D | None:
    """Start the 3-D map seen from above and a little south, the whole site in view (x right,
    y up on the screen, as a map is read); ``bounds`` = (x0, y0, x1, y1) in metres."""
    if bounds is None:
        return None
    x0, y0, x1, y1 = bounds
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    span = max(x1 - x0, y1 - y0, 1.0)
    return rrb.EyeControls3D(
        kind=rrb.Eye3DKind.Orbital,
        position=[cx, cy - 0.25 * span, 1.1 * span],
        look_target=[cx, cy, 0.0],
        eye_up=[0.0, 0.0, 1.0],
    )


def make_blueprint(
    camera_indices: list[int], map_bounds: tuple[float, float, float, float] | None = None
) -> rrb.Blueprint:
    cams = [rrb.Spatial2DView(name=f"Camera {i}", origin=camera_path(i)) for i in camera_indices]
    plots = [rrb.TimeSeriesView(name=title, origin=f"{PLOTS}/{key}") for title, key in SERIES]
    left = rrb.Vertical(
        # the cameras' frustums on the robot are in the map too
        rrb.Spatial3DView(name="Map", origin=MAP, eye_controls=map_eye(map_bounds)),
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
