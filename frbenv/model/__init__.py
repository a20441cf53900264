"""The data model: design schema (TOML), design parameters, oil, oil feed, units and errors.

The bottom layer of `frbenv`: it imports no other layer (docs/architecture.md).
"""
