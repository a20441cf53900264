"""The error base of frbenv and the store's error, here because infra imports no other layer.

`frbenv.model.errors` re-exports both (``from frbenv.model.errors import FrbError, StoreError``
keeps working); every other error class of frbenv lives there.
"""
from __future__ import annotations

__all__ = ["FrbError", "StoreError", "CampaignLeaseError"]


class FrbError(Exception):
    """Base class of every user-data and domain error of frbenv."""


class StoreError(FrbError, RuntimeError):
    """An evaluation store cannot be used (not a store, corrupt, newer schema, read-only, locked).

    ``path`` is the store file.
    """

    def __init__(self, message: str, *, path: str | None = None):
        super().__init__(message)
        self.path = path


class CampaignLeaseError(StoreError):
    """Another live process runs this campaign on this store (it holds the campaign's lease).

    ``campaign`` is its name; ``owner`` a dict with the holder's ``pid``, ``host``, ``since``
    (ISO time the lease was taken) and ``heartbeat`` (ISO time of its last sign of life).
    """

    def __init__(self, message: str, *, path: str | None = None, campaign: str = "",
                 owner: dict | None = None):
        super().__init__(message, path=path)
        self.campaign = campaign
        self.owner = dict(owner or {})
