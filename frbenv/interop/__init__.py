"""Interoperability with other rotordynamics codes: ROSS (``frbenv.interop.ross``, the ``[ross]``
extra; docs/ross.md).

Nothing here imports ROSS until a function needs it, so ``import frbenv.interop`` works on a core
install.

>>> from frbenv.interop import to_ross, from_ross
"""
from frbenv.interop.ross import film_tables, from_ross, ring_node, ross_dof_index, ross_unbalance, to_ross
from frbenv.interop.ross_compat import RossMissingError, import_ross

__all__ = ["RossMissingError", "film_tables", "from_ross", "import_ross", "ring_node", "ross_dof_index",
           "ross_unbalance", "to_ross"]
