"""What a run leaves behind: its rerun recording, its time series and its PNG plots.

- :mod:`~balance_sim.logging.series`: :class:`RunSeries`, per-tick numpy columns.
- :mod:`~balance_sim.logging.rerun_log`: :class:`RerunLogger` (an .rrd file, headless)
  and :class:`RunLogger` (the same interface, doing nothing).
- :mod:`~balance_sim.logging.blueprint`: the layout the .rrd opens on.
- :mod:`~balance_sim.logging.plots`: force.png, com.png, top.png, path.png.
"""

from balance_sim.logging.rerun_log import RerunLogger, RunLogger, open_logger
from balance_sim.logging.series import RunSeries

__all__ = ["RerunLogger", "RunLogger", "RunSeries", "open_logger"]
