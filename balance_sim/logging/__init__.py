"""What a run leaves behind: its rerun recording, its time series and its PNG plots.

- :mod:`~balance_sim.logging.series`: :class:`RunSeries`, per-tick numpy columns.
- :mod:`~balance_sim.logging.run_logger`: :class:`RunLogger`, the logging
  interface, doing nothing;
- :mod:`~balance_sim.logging.rerun_log`: :class:`RerunLogger` (an .rrd file, headless);
- :mod:`~balance_sim.logging.scene_geoms`: the model's geoms as rerun archetypes.
- :mod:`~balance_sim.logging.blueprint`: the layout the .rrd opens on.
- :mod:`~balance_sim.logging.plots`: force.png, com.png, top.png, path.png.
"""

from balance_sim.logging.rerun_log import RerunLogger, open_logger
from balance_sim.logging.run_logger import RunLogger
from balance_sim.logging.series import RunSeries

__all__ = ["RerunLogger", "RunLogger", "RunSeries", "open_logger"]
