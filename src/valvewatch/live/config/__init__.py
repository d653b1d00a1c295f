"""The monitor's configuration file (TOML), validated whole before anything starts.

``_schema`` declares what each table accepts (pydantic models); ``_config`` reads the
file with the bounded reader, validates it and checks it across tables and against the
valves' models; ``_model`` loads the model a valve's table names; ``_problems`` gathers
every problem found and raises them as one :class:`ConfigError`.
"""

from ._config import (
    MAX_CONFIG_BYTES,
    MonitorConfig,
    ServerConfig,
    SourceConfig,
    ValveConfig,
    is_loopback,
    load_config,
)
from ._example import EXAMPLE_CONFIG
from ._plant import PLANT_EXAMPLE_CONFIG, PlantConfig, load_plant_config
from ._problems import ConfigError
from ._schema import MODES, POLICIES, endpoint_parts, security_text
from ._types import WebhookConfig

__all__ = [
    "EXAMPLE_CONFIG",
    "MAX_CONFIG_BYTES",
    "MODES",
    "PLANT_EXAMPLE_CONFIG",
    "POLICIES",
    "ConfigError",
    "MonitorConfig",
    "PlantConfig",
    "ServerConfig",
    "SourceConfig",
    "ValveConfig",
    "WebhookConfig",
    "endpoint_parts",
    "is_loopback",
    "load_config",
    "load_plant_config",
    "security_text",
]
