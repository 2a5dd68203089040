"""Frozen result objects built from the native module's reports.

A report is a dict with the field names of the ``lure`` command's JSON output (numbers, strings,
lists, dicts; complex numbers as ``{"re": x, "im": y}``; an unbounded value as ``math.inf``).
A :class:`Record` exposes every field as an attribute, converted to what a NumPy user expects:
complex dicts become :class:`complex`, lists of numbers become read-only NumPy arrays (2-D for a
matrix), lists of complex dicts become complex arrays, nested dicts become records, lists of dicts
become tuples of records. :meth:`Record.to_dict` gives back the plain report (JSON-ready,
except that ``math.inf`` may appear where the command writes ``null`` for an unbounded value).
"""
from __future__ import annotations

import copy
import math
from typing import Any, ClassVar, Dict, Iterator, Mapping, Tuple, Type

import numpy as np

__all__ = ["Record"]


def _is_complex(v: Any) -> bool:
    return isinstance(v, dict) and len(v) == 2 and "re" in v and "im" in v


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _frozen_array(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


# Fields that are arrays even when empty (an empty list elsewhere is an empty tuple).
_ARRAY_KEYS = frozenset({"t", "e", "u", "y", "s", "x1", "x2", "sliding_starts", "leading_minors", "coefficients",
                         "time_constants", "floquet", "eigenvalues", "poles", "zeros", "reaching_point"})


def _convert(key: str, v: Any, children: Mapping[str, Type["Record"]]) -> Any:
    if isinstance(v, list) and not v:
        return _frozen_array(np.array([], dtype=complex if key in ("floquet", "eigenvalues", "poles", "zeros") else float)) \
            if key in _ARRAY_KEYS else ()
    if _is_complex(v):
        return complex(v["re"], v["im"])
    if isinstance(v, dict):
        return children.get(key, Record)(v)
    if isinstance(v, list):
        if v and all(_is_complex(x) for x in v):
            return _frozen_array(np.array([complex(x["re"], x["im"]) for x in v], dtype=complex))
        if v and all(isinstance(x, dict) for x in v):
            cls = children.get(key, Record)
            return tuple(cls(x) for x in v)
        if all(_is_number(x) for x in v):
            return _frozen_array(np.array(v, dtype=float))
        if v and all(isinstance(x, list) and all(_is_number(y) for y in x) for x in v):
            if len({len(x) for x in v}) == 1:
                return _frozen_array(np.array(v, dtype=float))
        return tuple(_convert(key, x, children) for x in v)
    return v


def _short(v: Any) -> str:
    if isinstance(v, np.ndarray):
        if v.size <= 6:
            return np.array2string(v, precision=6, separator=", ", max_line_width=10**6).replace("\n", "")
        return "array(shape=%s, dtype=%s)" % (v.shape, v.dtype)
    if isinstance(v, float):
        return "%.6g" % v if math.isfinite(v) else repr(v)
    if isinstance(v, complex):
        return "(%.6g%+.6gj)" % (v.real, v.imag)
    if isinstance(v, str) and len(v) > 60:
        return repr(v[:57] + "...")
    if isinstance(v, tuple) and len(v) > 4:
        return "(%s, ... %d items)" % (", ".join(_short(x) for x in v[:2]), len(v))
    if isinstance(v, tuple):
        return "(" + ", ".join(_short(x) for x in v) + ("," if len(v) == 1 else "") + ")"
    return repr(v)


def _large(v: Any) -> bool:
    return (isinstance(v, np.ndarray) and v.size > 6) or (isinstance(v, tuple) and len(v) > 4)


class Record:
    """A frozen report: fields as attributes, :meth:`to_dict` for the plain data.

    Subclasses name the fields their ``repr`` shows (``_show``) and the record types of their
    nested fields (``_children``); attribute aliases are in ``_aliases``.
    """

    __slots__ = ("_data", "_values")
    _show: ClassVar[Tuple[str, ...]] = ()
    _children: ClassVar[Dict[str, Type["Record"]]] = {}
    _aliases: ClassVar[Dict[str, str]] = {}

    def __init__(self, data: Mapping[str, Any]):
        object.__setattr__(self, "_data", dict(data))
        values = {k: _convert(k, v, self._children) for k, v in data.items()}
        object.__setattr__(self, "_values", values)

    def __getattr__(self, name: str) -> Any:
        values = object.__getattribute__(self, "_values")
        name = type(self)._aliases.get(name, name)
        try:
            return values[name]
        except KeyError:
            raise AttributeError("%s has no field %r (fields: %s)" % (type(self).__name__, name, ", ".join(values))) from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("%s is frozen" % type(self).__name__)

    def __delattr__(self, name: str) -> None:
        raise AttributeError("%s is frozen" % type(self).__name__)

    def __dir__(self) -> list:
        return sorted(set(object.__dir__(self)) | set(self._values) | set(self._aliases))

    def __getitem__(self, key: str) -> Any:
        return self.__getattr__(key)

    def __contains__(self, key: str) -> bool:
        return key in self._values

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def keys(self):
        """The field names."""
        return self._values.keys()

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Record) and type(other) is type(self) and other._data == self._data

    def __hash__(self) -> int:
        return hash((type(self).__name__, repr(self._data)))

    def to_dict(self) -> Dict[str, Any]:
        """The report as plain Python data (a deep copy)."""
        return copy.deepcopy(self._data)

    def __repr__(self) -> str:
        keys = self._show or tuple(k for k in self._values if not _large(self._values[k]))
        al = self._aliases
        inner = ", ".join("%s=%s" % (k, _short(self._values[al.get(k, k)])) for k in keys if al.get(k, k) in self._values)
        return "%s(%s)" % (type(self).__name__, inner)
