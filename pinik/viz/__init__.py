"""meshcat scenes of pinik's results: robots, hands, objects, data sets, tunnels, animations.

:class:`Scene` (in :mod:`pinik.viz.scene`) is the drawing surface: it records
offline and writes one self-contained page (:meth:`Scene.export_html`), or
drives a live meshcat viewer (``Scene(live=True)``). The ``show_*`` functions
build a whole view of one result on it. Visualisation only reads results;
nothing here changes them.
"""

from pinik.viz.grasps import (
    GraspStage,
    add_virtual_grasp,
    chain_geometry,
    grasp_pngs,
    grasp_stages,
    show_grasp,
    stick_ends,
)
from pinik.viz.pathplot import (
    JointBands,
    LadderRungs,
    joint_bands,
    ladder_rungs,
    path_figures,
    path_pngs,
    write_pngs,
)
from pinik.viz.paths import show_path
from pinik.viz.scene import (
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
from pinik.viz.searchplot import (
    SearchTrace,
    plot_search,
    search_png,
    search_trace,
    separating_joints,
)
from pinik.viz.solutions import ghost_colors, show_solutions

__all__ = [
    "CHROMIUM_FLAGS",
    "CONTACT_COLOR",
    "LIFT_COLOR",
    "ORANGE",
    "PALETTE",
    "PLACE_COLOR",
    "PUSH_COLOR",
    "TABLE_COLOR",
    "GraspStage",
    "JointBands",
    "LadderRungs",
    "RobotView",
    "Scene",
    "SearchTrace",
    "add_virtual_grasp",
    "chain_geometry",
    "chromium",
    "ghost_colors",
    "grasp_pngs",
    "grasp_stages",
    "joint_bands",
    "ladder_rungs",
    "path_figures",
    "path_pngs",
    "plot_search",
    "render_png",
    "search_png",
    "search_trace",
    "separating_joints",
    "show_grasp",
    "show_path",
    "show_solutions",
    "stick_ends",
    "write_pngs",
]
