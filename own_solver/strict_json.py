"""Strict JSON (RFC 8259) for the values DEM runs hold: the one place that says how infinities
and NaN are written.

JSON has no NaN or Infinity. A rigid wall's Young's modulus, an unbreakable bond's strength and
every other infinite *parameter* is written as the string ``"inf"`` (``"-inf"``) and read back
as a float; a non-finite *result* (an observable that could not be measured, an undefined
error) is ``null``. numpy arrays and scalars become lists and Python numbers, tuples lists,
paths strings, so the output is always ``json.dumps(..., allow_nan=False)``-safe.

>>> encode({"E": float("inf"), "x": [1.0, float("nan")]})
{'E': 'inf', 'x': [1.0, None]}
>>> encode({"runs": [{"params": {"E": float("inf")}, "value": float("inf")}]},
...        infinity="null", string_infinity_under=("params",))
{'runs': [{'params': {'E': 'inf'}, 'value': None}]}
>>> decode({"E": "inf", "x": ["-inf", 2.0]})
{'E': inf, 'x': [-inf, 2.0]}
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import PurePath
from typing import Any

INF, NEG_INF = "inf", "-inf"


def encode(obj: Any, *, infinity: str = "string", nan: str = "null",
           string_infinity_under: tuple[str, ...] = ()) -> Any:
    """The strict-JSON form of ``obj``.

    ``infinity``: ``"string"`` writes ±inf as "inf"/"-inf", ``"null"`` as null (except under a
    mapping key in ``string_infinity_under``, where it is the string again: parameters inside a
    results document). ``nan``: ``"null"`` writes NaN as null, ``"error"`` refuses it.
    """
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        if math.isnan(obj):
            if nan == "error":
                raise ValueError("NaN cannot be written as strict JSON")
            return None
        if math.isinf(obj):
            if infinity == "string":
                return INF if obj > 0 else NEG_INF
            return None
        return obj
    if isinstance(obj, Mapping):
        return {str(k): encode(v, infinity="string" if k in string_infinity_under else infinity,
                               nan=nan, string_infinity_under=string_infinity_under)
                for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [encode(v, infinity=infinity, nan=nan, string_infinity_under=string_infinity_under)
                for v in obj]
    if isinstance(obj, PurePath):
        return str(obj)
    kind = getattr(getattr(obj, "dtype", None), "kind", "")
    if kind in ("b", "i", "u") or (kind == "f" and _all_finite(obj)):
        return obj.tolist()  # what the element-wise recursion below gives, at C speed
    if hasattr(obj, "tolist"):  # numpy arrays and scalars
        return encode(obj.tolist(), infinity=infinity, nan=nan,
                      string_infinity_under=string_infinity_under)
    return str(obj)


def _all_finite(array) -> bool:
    import numpy as np

    return bool(np.isfinite(array).all())


def decode(obj: Any) -> Any:
    """Read strict JSON back: the strings "inf"/"-inf" become ±inf, recursively."""
    if obj == INF:
        return math.inf
    if obj == NEG_INF:
        return -math.inf
    if isinstance(obj, dict):
        return {k: decode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [decode(v) for v in obj]
    return obj
