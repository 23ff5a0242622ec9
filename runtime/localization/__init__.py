"""Localization: the thesis's particle filter (§3.1, App. A), its alternatives, and an exact
histogram reference filter. Pure computation over numpy arrays and a site; no I/O, so the
robot, the replay tool and the simulation-based placement scorer run the very same code.

    from runtime.localization import make_filter, CameraFov
    flt = make_filter("thesis", site, markers, seed=0)     # name, dict ({'base': ...}) or YAML
    flt.reset(pose=(x, y, theta), cov=None)                # Gaussian (config start_sigma) or
                                                           # uniform over free space (start)
    flt.predict(d_lin, d_ang, angle_source="gyro", noise_scale=1.0)   # odometry increment
    info = flt.update_markers({17, 42}, fov=CameraFov.ring(5, 28.5))   # -> UpdateInfo
    flt.update_bump(left=True, right=False)                            # -> UpdateInfo
    est = flt.estimate()                                   # -> Estimate

Named configs (``NAMED_CONFIGS``): ``thesis`` (uniform visibility 1/ν, low-variance resampling
after every update), ``binary``, ``gradient`` (App. A), ``kld`` (Fox 2003), ``amcl-recovery``
(augmented MCL), ``dead-reckoning`` (odometry only), ``histogram`` (exact grid filter). Every
knob is a field of :class:`FilterConfig`; bad values raise ``plumbing.errors.InputError`` naming
the field.

Choices where the thesis is open (all configurable, details in the module docstrings):

* motion noise (:mod:`.motion`): turn-then-move; variances linear in |turn| and |distance|,
  plus a heading random walk while driving, discretized exactly, so the law is
  partition-invariant and the runtime may call ``predict`` once per motion primitive;
* ``angle_source='create'`` multiplies the heading variances by ``create_angle_var_scale``
  (10): the Create's own angle is "quite inaccurate" (§5.2), the gyro is the default;
* undetected markers count as z = 0 only inside some camera's FOV and range (rule ``fov``,
  :mod:`.fov`); ``fov=None`` means omnidirectional cameras seeing as far as R;
* bump model (:mod:`.bump`): Gaussian in the distance from the bumper point (0.17 m, ±35°)
  to the nearest wall, σ = 0.08 m, with a 1 % outlier floor.

Output (:class:`Estimate`): weighted mean (circular mean for θ) and covariance; ``ess`` =
1/Σw² of the last weighting, before resampling; ``spread`` = sqrt(trace of the x–y
covariance), i.e. the RMS distance of the particles from the mean (m); particles and weights;
``timing`` in ms of the last predict / update / resample / estimate.

Bad input (:mod:`.inputs`): non-finite odometry → InputError, filter unchanged (``predict``
takes increments, so there is no dt); unknown marker IDs → ignored, listed in
``UpdateInfo.unknown_ids`` and logged; empty marker list → allowed, marker updates are
no-ops; all weights zero → ``on_zero_weights`` (keep the prior, or re-initialize uniformly),
logged; the pose is never NaN. Log messages go to the ``runtime.localization`` logger.

Speed: ``python -m runtime.localization.bench [--json]`` (numba kernels vs plain numpy).
"""

from .config import DEFAULT_FILTER, NAMED_CONFIGS, FilterConfig, load_filter_config
from .estimate import Estimate, UpdateInfo
from .factory import make_filter
from .fov import CameraFov

__all__ = [
    "DEFAULT_FILTER",
    "NAMED_CONFIGS",
    "CameraFov",
    "Estimate",
    "FilterConfig",
    "UpdateInfo",
    "load_filter_config",
    "make_filter",
]
