"""The live path's OPC UA side (needs asyncua, the ``valvewatch[live]`` extra).

``_client`` holds the helpers the clients share (resolving nodes, subscribing to every
sample); ``_service`` the monitor service (OPC UA in, one monitor per valve, the store);
``_heap`` keeps the running service's long-lived objects out of the cyclic collector's
passes; ``_server`` the monitor's own server (each valve's NE 107 status and alarm);
``_simplant`` the ``sim-plant`` server publishing the simulated plant's valves;
``_security`` OPC UA security both ways (asyncua's), ``_certificate`` the application
instance certificates ``valvewatch certificate create`` makes.
"""

from ._certificate import CreatedCertificate, create_certificate
from ._client import subscribe_every_sample
from ._server import MONITOR_NAMESPACE, MonitorServer, PublishedStatus, status_node_id
from ._service import MonitorService
from ._simplant import SIM_PLANT_NAMESPACE, SimPlantServer, serve

__all__ = [
    "MONITOR_NAMESPACE",
    "SIM_PLANT_NAMESPACE",
    "CreatedCertificate",
    "MonitorServer",
    "MonitorService",
    "PublishedStatus",
    "SimPlantServer",
    "create_certificate",
    "serve",
    "status_node_id",
    "subscribe_every_sample",
]
