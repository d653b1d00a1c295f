"""The monitor configuration's values: what :func:`load_config` returns."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..._users import Users
from .._status import TrainingEnvelope
from ..alarms import AlarmConfig
from ._schema import SourceTable

__all__ = ["MonitorConfig", "ServerConfig", "SourceConfig", "ValveConfig", "WebhookConfig"]

#: ``[source]``, as validated (relative file names resolved against the file's folder).
SourceConfig = SourceTable


@dataclass(frozen=True)
class WebhookConfig:
    """``[alarm] webhook``: where alarm notifications are POSTed (JSON).

    Attributes
    ----------
    url : str
        An ``http://`` or ``https://`` URL.
    timeout_s : float
        Each attempt's timeout, s (``webhook_timeout_s``, default 5).
    retries : int
        Attempts after a failed one (``webhook_retries``, default 2), 1 s, 2 s, ... apart.
    """

    url: str
    timeout_s: float = 5.0
    retries: int = 2


@dataclass(frozen=True)
class ServerConfig:
    """``[server]``: the monitor's own OPC UA server.

    Attributes
    ----------
    endpoint : str
    security : tuple of str
        The policies offered, ``"POLICY,MODE"`` each, or ``("None",)``.
    certificate, private_key : Path or None
        The server's application instance certificate and key.
    trusted_clients : tuple of Path
        Client application certificates trusted (empty: any client certificate, users
        still authenticated).
    anonymous : bool
        Whether anonymous sessions may browse and read (never act).
    users : Users
        The named users; an operator may call Acknowledge, Shelve and Unshelve.
    """

    endpoint: str
    security: tuple[str, ...] = ("None",)
    certificate: Path | None = None
    private_key: Path | None = None
    trusted_clients: tuple[Path, ...] = ()
    anonymous: bool = True
    users: Users = field(default_factory=Users, compare=False)

    @property
    def secure(self) -> bool:
        return self.security != ("None",)


@dataclass(frozen=True)
class ValveConfig:
    """One ``[[valve]]`` table, with its model loaded.

    Attributes
    ----------
    name, model_path, input, position : str
        The valve, its model file, and its signals' node ids or browse paths.
    input_range, position_range : (float, float)
        Engineering values that map to 0 and 1.
    dt : float
        The model's sample time, s: samples are resampled to it.
    window : int
        Samples per window (the calibrated rule's).
    max_gap_s : float
        Longest step between samples bridged by resampling; longer steps split the
        stream into segments, as ``detect`` does for a file.
    resample : {'linear', 'previous'}
    stale_after_s : float
        Wall-clock time without a sample with a new source time stamp after which the
        signals are stale.
    envelope : TrainingEnvelope
    alarm : AlarmConfig
    predictor, rule : object
        The loaded model's predictor and its calibrated rule.
    frozen_after_s, input_frozen_after_s : float
        Source time, s, after which a position (input) that repeats exactly the same
        value is frozen, hence stale; ``inf``: never (the defaults here; ``load_config``
        makes the position's the longer of 60 s and one window).
    max_ahead_s : float
        A sample stamped more than this ahead of the monitor's clock is refused
        (``[source] max_ahead_s``).
    tags : dict of str
        The valve's tag metadata (``description``, ``service``, ``area``, ``unit``) as
        far as the table gives it; the dashboard shows it.
    """

    name: str
    model_path: str
    input: str
    position: str
    input_range: tuple[float, float]
    position_range: tuple[float, float]
    dt: float
    window: int
    max_gap_s: float
    resample: str
    stale_after_s: float
    envelope: TrainingEnvelope
    alarm: AlarmConfig
    predictor: Any = field(repr=False, compare=False)
    rule: Any = field(repr=False, compare=False)
    frozen_after_s: float = math.inf
    input_frozen_after_s: float = math.inf
    max_ahead_s: float = 5.0
    #: The loaded :class:`~valvewatch.model.ValveModel` (its physical fit, its facts).
    model: Any = field(default=None, repr=False, compare=False)
    tags: dict[str, str] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class MonitorConfig:
    """The whole configuration; ``warnings`` are the findings that may be legitimate.

    ``web`` is the ``[web]`` table as written (None without one): the dashboard's, which
    checks it (:func:`valvewatch.web.web_settings`).
    """

    path: Path
    source: SourceConfig
    store_path: Path
    flush_s: float
    server: ServerConfig | None
    valves: tuple[ValveConfig, ...]
    warnings: tuple[str, ...] = ()
    web: dict[str, Any] | None = field(default=None, compare=False)
    webhook: WebhookConfig | None = None

    @property
    def server_endpoint(self) -> str | None:
        """``[server] endpoint``, or None without a ``[server]`` table."""
        return None if self.server is None else self.server.endpoint


# --- loading ---
