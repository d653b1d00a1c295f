"""The monitor's configuration file (TOML), validated whole before anything starts.

``_config`` reads and checks the file; ``_model`` loads the model a valve's table names;
``_problems`` gathers every problem found and raises them as one :class:`ConfigError`.
"""

from ._config import MonitorConfig, SourceConfig, ValveConfig, load_config
from ._problems import ConfigError

__all__ = ["ConfigError", "MonitorConfig", "SourceConfig", "ValveConfig", "load_config"]
