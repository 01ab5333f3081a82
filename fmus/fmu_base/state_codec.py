# state_codec.py - the FMU state as JSON plus raw arrays, versioned, read without running code
"""An explicit, versioned format for fmi2GetFMUstate / fmi2SerializeFMUstate.

A host hands a saved state back as bytes; unpickling them would run whatever
they name.  This format is data only:

    MAGIC (8 bytes) | version (uint16) | header length (uint32) | header (JSON, UTF-8) | array blobs

The header is the instance's attribute graph: JSON numbers, strings, lists,
and tagged objects for tuples, dicts with any keys, sets, numpy arrays (by
dtype, shape and offset into the blobs, plain numeric and boolean dtypes
only), enums, instances of the FMU's own classes, their functions and bound
methods, and ``functools.partial``.  Objects shared or cyclic in the graph
are written once and referenced by number, so sharing survives the round
trip.  Decoding only *looks up* classes and functions in modules already
loaded whose names start with one of the allowed prefixes (the FMU's own
packages); it never imports, and it rebuilds an instance by filling the
``__dict__`` of ``object.__new__(cls)``, so no constructor or ``__reduce__``
runs.  Anything else is refused with a :class:`StateFormatError`.
"""
from enum import Enum
import functools
import json
import struct
import sys
import types

import numpy as np

__all__ = ["MAGIC", "VERSION", "StateFormatError", "encode_state", "decode_state"]

MAGIC = b"AUVDKST\x00"
VERSION = 1
_HEAD = struct.Struct("<8sHI")
_DTYPES = frozenset(("float64", "float32", "int64", "int32", "int16", "int8", "uint64", "uint32",
                     "uint16", "uint8", "bool", "complex128"))
_SCALARS = (bool, int, float, str, type(None))


class StateFormatError(ValueError):
    """Bytes that are not a state of this format, or a graph it cannot hold."""


def _allowed(module, prefixes):
    return any(module == p or module.startswith(p) for p in prefixes)


class _Encoder:
    def __init__(self, prefixes):
        self.prefixes, self.blobs, self.size, self.ids = prefixes, [], 0, {}

    def _name(self, obj):
        module, qual = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
        if module is None or qual is None or not _allowed(module, self.prefixes) or "<" in qual:
            raise StateFormatError(f"cannot save {obj!r}: not a class or function of "
                                   f"{', '.join(self.prefixes)}")
        return f"{module}:{qual}"

    def value(self, v):
        # numpy first: np.float64 is a float, and must come back as np.float64
        if isinstance(v, np.ndarray):
            return self._array(v)
        if isinstance(v, np.generic):
            return {"scalar": self._array(np.asarray(v))}
        if isinstance(v, _SCALARS) and not isinstance(v, Enum):
            if isinstance(v, float) and not np.isfinite(v):
                return {"float": repr(v)}
            return v
        if isinstance(v, Enum):
            return {"enum": self._name(type(v)), "value": self.value(v.value)}
        if isinstance(v, tuple):
            return {"tuple": [self.value(x) for x in v]}
        if isinstance(v, (frozenset, set)):
            return {"frozenset" if isinstance(v, frozenset) else "set": [self.value(x) for x in v]}
        if isinstance(v, (types.FunctionType, type)):
            return {"global": self._name(v)}
        # the rest may be shared or cyclic: written once, referenced by number after
        key = id(v)
        if key in self.ids:
            return {"ref": self.ids[key][0]}
        n = len(self.ids)
        self.ids[key] = (n, v)          # keeps v alive, so its id is not reused meanwhile
        if isinstance(v, list):
            return {"id": n, "list": [self.value(x) for x in v]}
        if isinstance(v, dict):
            return {"id": n, "dict": [[self.value(k), self.value(x)] for k, x in v.items()]}
        if isinstance(v, types.MethodType):
            return {"id": n, "method": v.__func__.__name__, "self": self.value(v.__self__)}
        if isinstance(v, functools.partial):
            return {"id": n, "partial": self.value(v.func), "args": self.value(v.args),
                    "keywords": self.value(dict(v.keywords))}
        if hasattr(v, "__dict__") and not hasattr(type(v), "__slots__"):
            return {"id": n, "object": self._name(type(v)), "state": self.value(dict(vars(v)))}
        raise StateFormatError(f"cannot save a {type(v).__module__}.{type(v).__qualname__}")

    def _array(self, a):
        if a.dtype.name not in _DTYPES:
            raise StateFormatError(f"cannot save an array of dtype {a.dtype}")
        # the memory order is kept: a product can round differently in another layout
        order = "F" if a.flags.f_contiguous and not a.flags.c_contiguous else "C"
        data = a.tobytes(order=order)
        self.blobs.append(data)
        out = {"array": a.dtype.name, "shape": list(a.shape), "order": order, "offset": self.size,
               "nbytes": len(data)}
        self.size += len(data)
        return out


class _Decoder:
    def __init__(self, prefixes, blobs):
        self.prefixes, self.blobs, self.objects = prefixes, blobs, {}

    def _lookup(self, name):
        module, _, qual = name.partition(":")
        if not _allowed(module, self.prefixes) or module not in sys.modules:
            raise StateFormatError(f"the state names {name!r}, not a loaded module of this FMU")
        obj = sys.modules[module]
        for part in qual.split("."):
            obj = getattr(obj, part, None)
            if obj is None:
                raise StateFormatError(f"the state names {name!r}, which this FMU does not have")
        return obj

    def value(self, v):
        if not isinstance(v, dict):
            if isinstance(v, list):
                raise StateFormatError("a bare list in the state")
            return v
        if "ref" in v:
            if v["ref"] not in self.objects:
                raise StateFormatError(f"reference {v['ref']} before its object")
            return self.objects[v["ref"]]
        if "float" in v:
            return float(v["float"])
        if "array" in v:
            return self._array(v)
        if "scalar" in v:
            return self._array(v["scalar"])[()]
        if "enum" in v:
            cls = self._lookup(v["enum"])
            if not (isinstance(cls, type) and issubclass(cls, Enum)):
                raise StateFormatError(f"{v['enum']} is not an enum")
            return cls(self.value(v["value"]))
        if "tuple" in v:
            return tuple(self.value(x) for x in v["tuple"])
        if "set" in v:
            return {self.value(x) for x in v["set"]}
        if "frozenset" in v:
            return frozenset(self.value(x) for x in v["frozenset"])
        if "global" in v:
            return self._lookup(v["global"])
        n = v.get("id")
        if "list" in v:
            out = self.objects[n] = []
            out.extend(self.value(x) for x in v["list"])
            return out
        if "dict" in v:
            out = self.objects[n] = {}
            for k, x in v["dict"]:
                out[self.value(k)] = self.value(x)
            return out
        if "object" in v:
            cls = self._lookup(v["object"])
            if not isinstance(cls, type):
                raise StateFormatError(f"{v['object']} is not a class")
            obj = self.objects[n] = object.__new__(cls)
            obj.__dict__.update(self.value(v["state"]))
            return obj
        if "method" in v:
            owner = self.value(v["self"])
            out = self.objects[n] = getattr(owner, v["method"])
            return out
        if "partial" in v:
            out = self.objects[n] = functools.partial(self.value(v["partial"]), *self.value(v["args"]),
                                                      **self.value(v["keywords"]))
            return out
        raise StateFormatError(f"unknown entry {sorted(v)[:3]} in the state")

    def _array(self, v):
        if v["array"] not in _DTYPES:
            raise StateFormatError(f"an array of dtype {v['array']!r} in the state")
        lo, n = int(v["offset"]), int(v["nbytes"])
        if lo < 0 or n < 0 or lo + n > len(self.blobs):
            raise StateFormatError("an array beyond the end of the state")
        order = "F" if v.get("order") == "F" else "C"
        a = np.frombuffer(self.blobs[lo:lo + n], dtype=v["array"])
        return np.array(a.reshape([int(s) for s in v["shape"]], order=order), order=order)


def encode_state(attributes, prefixes):
    """The bytes of a state: ``attributes`` (a dict of the instance's attributes)."""
    enc = _Encoder(tuple(prefixes))
    header = json.dumps(enc.value(dict(attributes)), separators=(",", ":")).encode()
    return _HEAD.pack(MAGIC, VERSION, len(header)) + header + b"".join(enc.blobs)


def decode_state(data, prefixes):
    """The attribute dict saved in ``data``; raises StateFormatError for foreign bytes."""
    data = bytes(data)
    if len(data) < _HEAD.size:
        raise StateFormatError("too short to be a state")
    magic, version, n = _HEAD.unpack_from(data)
    if magic != MAGIC:
        raise StateFormatError("not an auvdock FMU state (wrong magic)")
    if version != VERSION:
        raise StateFormatError(f"state format version {version}; this FMU reads version {VERSION}")
    header = data[_HEAD.size:_HEAD.size + n]
    if len(header) != n:
        raise StateFormatError("truncated header")
    try:
        tree = json.loads(header.decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise StateFormatError(f"unreadable header ({exc})") from None
    out = _Decoder(tuple(prefixes), data[_HEAD.size + n:]).value(tree)
    if not isinstance(out, dict):
        raise StateFormatError("the state is not an attribute table")
    return out
