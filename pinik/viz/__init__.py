"""meshcat scenes of pinik's results: robots, hands, objects, data sets, tunnels, animations.

:class:`Scene` (in :mod:`pinik.viz.scene`) is the drawing surface: it records
offline and writes one self-contained page (:meth:`Scene.export_html`), or
drives a live meshcat viewer (``Scene(live=True)``). The ``show_*`` functions
build a whole view of one result on it. Visualisation only reads results;
nothing here changes them.
"""

from .scene import (
    CHROMIUM_FLAGS,
    CONTACT_COLOR,
    LIFT_COLOR,
    ORANGE,
    PALETTE,
    PLACE_COLOR,
    PUSH_COLOR,
    TABLE_COLOR,
    RobotView,
    Scene,
    chromium,
    render_png,
)

__all__ = [
    "CHROMIUM_FLAGS",
    "CONTACT_COLOR",
    "LIFT_COLOR",
    "ORANGE",
    "PALETTE",
    "PLACE_COLOR",
    "PUSH_COLOR",
    "TABLE_COLOR",
    "RobotView",
    "Scene",
    "chromium",
    "render_png",
]
