"""Browser visualization of robokin chains with meshcat (install with ``pip install "robokin[viz]"``).

``import robokin`` never imports this package; import it explicitly::

    from robokin.viz import Viewer

    with Viewer(chain) as viewer:
        viewer.display(q)
"""

import warnings as _warnings

try:
    with _warnings.catch_warnings():
        # meshcat 0.3.2 imports a pyzmq module that warns of its own deprecation; the viewer
        # does not use it.
        _warnings.filterwarnings("ignore", "zmq.eventloop.ioloop is deprecated", DeprecationWarning)
        import meshcat.geometry  # noqa: F401  (checks the optional dependency before anything else)
    import tornado.web  # noqa: F401
    import umsgpack  # noqa: F401
except ImportError as _missing:
    from ._errors import MissingDependencyError

    raise MissingDependencyError(
        (getattr(_missing, "name", None) or "meshcat").split(".")[0],
        "viz",
        "robokin.viz (the browser viewer)",
    ) from _missing

from ._errors import MissingDependencyError, ViewerError
from ._scene import distinct_colors
from ._viewer import Layout, StandInWarning, Viewer

__all__ = ["Layout", "MissingDependencyError", "StandInWarning", "Viewer", "ViewerError", "distinct_colors"]
