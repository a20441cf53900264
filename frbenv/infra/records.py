"""What the evaluation store gives back: `Record`, `CampaignInfo`, and the
`Outcome` an evaluated function may return."""
from __future__ import annotations

import dataclasses
from typing import Any

__all__ = ["CampaignInfo", "Outcome", "Record"]


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What an evaluated function may return instead of bare metrics.

    Attributes
    ----------
    metrics : object
        JSON-able results (usually a dict of floats), returned to the caller.
    timings : dict or None
        Named phase durations, s (e.g. ``{"equilibrium_s": 0.01, "eigen_s": 0.002}``).
    artefacts : dict or list or None
        Paths of files written by the evaluation (waterfalls, time series).
    """

    metrics: Any
    timings: dict | None = None
    artefacts: dict | list | None = None


@dataclasses.dataclass(frozen=True)
class Record:
    """One stored evaluation, as read back from the store.

    ``item_index`` and ``seq`` are set when the record was listed for a campaign:
    the item's position in the campaign's input and the order of completion (1, 2, ...).
    ``host`` and ``pid`` name the process that computed the evaluation.

    Attributes
    ----------
    key, design_hash : str
        The evaluation's key (`evaluation_key`) and its design's hash.
    fidelity : str
    design, settings : dict
        What was evaluated.
    code_version : str
    metrics, artefacts
        The result (JSON) and the paths of files the evaluation wrote.
    timings : dict
        Named phase durations, s.
    cost_s : float or None
        Wall time of the evaluation, s.
    created_at : str
        UTC, ISO 8601.
    host, pid
    item_index, seq : int or None
    """

    key: str
    design_hash: str
    fidelity: str
    design: dict
    settings: dict
    code_version: str
    metrics: Any
    timings: dict
    artefacts: Any
    cost_s: float | None
    created_at: str
    host: str
    pid: int
    item_index: int | None = None
    seq: int | None = None


@dataclasses.dataclass(frozen=True)
class CampaignInfo:
    """A named campaign in a store: how it was started and with what settings.

    Attributes
    ----------
    name, method : str
    settings : dict
    started_at : str
        UTC, ISO 8601.
    code_version : str
    host, pid
        The process that started it.
    """

    name: str
    method: str
    settings: dict
    started_at: str
    code_version: str
    host: str
    pid: int
