"""The monitor's configuration file (TOML), validated whole before anything starts.

``_config`` reads and checks the file; ``_model`` loads the model a valve's table names.
"""

from ._config import ConfigError, MonitorConfig, SourceConfig, ValveConfig, load_config

__all__ = ["ConfigError", "MonitorConfig", "SourceConfig", "ValveConfig", "load_config"]
