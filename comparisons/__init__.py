"""Observables -> checks -> reports. Never imports engines (nor workbench/).

``observables``: pure functions on the trajectory tables, the same for every engine.
``checks``: the Check row, Tolerance and Reference, and the verdict logic.
"""

from .checks import CHECK_FIELDS, VERDICTS, Check, Reference, Tolerance, compare

__all__ = ["CHECK_FIELDS", "VERDICTS", "Check", "Reference", "Tolerance", "compare"]
