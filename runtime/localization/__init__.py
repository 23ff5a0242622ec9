"""Localization: the thesis's particle filter (§3.1, App. A), its alternatives, and an exact
histogram reference filter. Pure computation over numpy arrays and a site; no I/O.

    from runtime.localization import make_filter, CameraFov
    flt = make_filter("thesis", site, markers, seed=0)     # or a dict / YAML path
    flt.reset(pose=(x, y, theta))                          # Gaussian start (config start_sigma)
    flt.predict(d_lin, d_ang)                              # odometry increment (m, rad)
    info = flt.update_markers({17, 42}, fov=CameraFov.ring(5, 28.5))
    flt.update_bump(left=True, right=False)
    est = flt.estimate()                                   # mean, cov, ess, spread, particles...

Named configs (NAMED_CONFIGS): thesis, binary, gradient, kld, amcl-recovery, dead-reckoning,
histogram. Bad configs raise codec.errors.InputError naming the field. Bad inputs: see
:mod:`runtime.localization.inputs`. Benchmark: ``python -m runtime.localization.bench``.
"""

from .config import NAMED_CONFIGS, FilterConfig, load_filter_config
from .estimate import Estimate, UpdateInfo
from .factory import make_filter
from .fov import CameraFov

__all__ = [
    "NAMED_CONFIGS",
    "CameraFov",
    "Estimate",
    "FilterConfig",
    "UpdateInfo",
    "load_filter_config",
    "make_filter",
]
