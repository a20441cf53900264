"""The error base of frbenv and the store's error, here because infra imports no other layer.

`frbenv.model.errors` re-exports both (``from frbenv.model.errors import FrbError, StoreError``
keeps working); every other error class of frbenv lives there.
"""
from __future__ import annotations

__all__ = ["FrbError", "StoreError", "CampaignLeaseError"]


class FrbError(Exception):
    """Base class of every user-data and domain error of frbenv.

    ``except FrbError`` catches what bad input or a failed analysis raises (`InputError`,
    `DesignError`, `ConvergenceError`, `SimulationError`, `StoreError`, ...); the ``frb`` command
    prints such an error as ``frb CMD: error: ...`` and exits with status 2. An exception that is
    no `FrbError` is a bug.
    """


class StoreError(FrbError, RuntimeError):
    """An evaluation store cannot be used (not a store, corrupt, newer schema, read-only, locked).

    Raised when a store is opened or written (`frbenv.infra.store`). Also a ``RuntimeError``.

    Attributes
    ----------
    path : str or None
        The store file.
    """

    def __init__(self, message: str, *, path: str | None = None):
        super().__init__(message)
        self.path = path


class CampaignLeaseError(StoreError):
    """Another live process runs this campaign on this store (it holds the campaign's lease).

    Raised when a run starts a campaign whose lease another live run holds (the store's
    ``start_campaign``, and the campaign runner); the message names the holder.

    Attributes
    ----------
    path : str or None
        The store file.
    campaign : str
        The campaign's name.
    owner : dict
        The holder's ``pid``, ``host``, ``since`` (ISO time the lease was taken) and
        ``heartbeat`` (ISO time of its last sign of life).
    """

    def __init__(self, message: str, *, path: str | None = None, campaign: str = "",
                 owner: dict | None = None):
        super().__init__(message, path=path)
        self.campaign = campaign
        self.owner = dict(owner or {})
