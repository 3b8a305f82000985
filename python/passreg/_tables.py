"""Tables in and out of the native module.

In: a path (``str`` or ``os.PathLike``: a CSV file read by the library), a pandas
DataFrame, or a mapping of column name to sequence (list, tuple, NumPy array). DataFrames
and mappings are handed to the library as columns; the library checks every value and
names the row of a bad one (``measurements row 3: azimuth_deg NaN is not finite``).
Datetimes (``datetime64``, naive ones taken as UTC, or pandas datetimes with a time zone)
become ISO 8601 UTC text, which the library reads to the nanosecond.

Out: columns as the native module returns them, as a pandas DataFrame when pandas is
installed (``frame=None`` or ``True``), else as a dict of NumPy arrays (text columns as
arrays of ``object``).
"""

from __future__ import annotations

import os
from typing import Any, Dict, Mapping, Optional

import numpy as np

_pandas: Any = None
_pandas_checked = False


def pandas() -> Any:
    """The pandas module, or None when it is not installed (imported on first use)."""
    global _pandas, _pandas_checked
    if not _pandas_checked:
        try:
            import pandas as pd  # noqa: PLC0415 (slow to import: only when needed)
        except ImportError:
            pd = None
        _pandas, _pandas_checked = pd, True
    return _pandas


def _is_frame(obj: Any) -> bool:
    return type(obj).__module__.split(".")[0] == "pandas" and hasattr(obj, "columns")


_INT64_MAX = np.iinfo(np.int64).max
# NumPy's dtypes of native float64, int64 and object arrays are these singletons.
_AS_IS = (np.dtype(np.float64), np.dtype(np.int64), np.dtype(object))


def column_in(v: Any) -> Any:
    """A column as the native module takes it, with every value as it was: ``float64`` and
    ``int64`` arrays (other numeric dtypes converted exactly), unicode arrays as their
    UTF-32 code units (``("utf32", 2-D uint32 array)``), anything else as it is (the
    native module reads it element by element)."""
    if not isinstance(v, np.ndarray) or v.ndim != 1:
        return v
    dt = v.dtype
    if dt is _AS_IS[0] or dt is _AS_IS[1] or dt is _AS_IS[2]:
        return v  # strided arrays are copied by the native module
    k = dt.kind
    if k == "f":
        if v.dtype.itemsize > 8:  # long double: not exactly a float64
            return v.astype(object)
        return np.ascontiguousarray(v, dtype=np.float64)
    if k in "iu":
        if k == "u" and v.dtype.itemsize == 8 and v.size and v.max() > _INT64_MAX:
            return v.astype(object)
        return np.ascontiguousarray(v, dtype=np.int64)
    if k == "S":
        v = np.char.decode(v, "utf-8")
        k = "U"
    if k == "M":
        # Datetimes (naive: UTC) as ISO 8601 UTC text, which the library reads exactly.
        v = np.datetime_as_string(v, unit="auto", timezone="UTC")
        k = "U"
    if k == "m":
        v = v.astype(str)
        k = "U"
    if k == "U":
        a = np.ascontiguousarray(v, dtype=f"<U{max(1, v.dtype.itemsize // 4)}")
        return ("utf32", a.view(np.uint32).reshape(a.size, -1))
    if k == "b":
        return v.astype(object)
    return v


def _series_in(s: Any) -> Any:
    if isinstance(s.dtype, np.dtype):
        return column_in(s.to_numpy())
    if getattr(s.dtype, "tz", None) is not None:
        # Datetimes with a time zone: the same instants in UTC (missing ones as None).
        return column_in(s.dt.tz_convert("UTC").dt.tz_localize(None).to_numpy())
    # pandas extension dtypes (nullable integers, strings, categories): missing as None.
    return column_in(s.to_numpy(dtype=object, na_value=None))


def table_in(obj: Any, what: str) -> Any:
    """``obj`` as the native module takes a table: a path string or a dict of columns."""
    if isinstance(obj, (str, os.PathLike)):
        return os.fspath(obj)
    if _is_frame(obj):
        return {str(c): _series_in(obj[c]) for c in obj.columns}
    if isinstance(obj, Mapping):
        return {k: column_in(v) for k, v in obj.items()}
    raise TypeError(
        f"{what}: expected a path, a pandas DataFrame or a mapping of column name to "
        f"sequence, got {type(obj).__name__}"
    )


def table_out(columns: Dict[str, Any], frame: Optional[bool] = None) -> Any:
    """Columns as a DataFrame (``frame`` None: when pandas is installed) or a dict."""
    pd = pandas() if frame is None or frame else None
    if frame and pd is None:
        raise ImportError("frame=True needs pandas: pip install pandas")
    if pd is not None:
        return pd.DataFrame(columns)
    out = {}
    for name, col in columns.items():
        if isinstance(col, np.ndarray):
            out[name] = col
        else:
            a = np.empty(len(col), dtype=object)
            a[:] = col
            out[name] = a
    return out
