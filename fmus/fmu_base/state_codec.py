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
from dataclasses import dataclass, fields, is_dataclass
from enum import Enum
import functools
import json
import math
import struct
import sys
import types
import typing
from typing import Annotated, Optional, Union

import numpy as np

__all__ = ["MAGIC", "VERSION", "StateFormatError", "encode_state", "decode_state", "Num", "Count", "Shape",
           "Text", "Items", "Keys", "Vec3", "NonNegative", "Position", "MaybeNan", "NOT_STATE", "spec_for",
           "record_of", "optional", "snapshot", "restore_into", "state_problem"]

MAGIC = b"AUVDKST\x00"
VERSION = 1
_HEAD = struct.Struct("<8sHI")
_DTYPES = frozenset(("float64", "float32", "int64", "int32", "int16", "int8", "uint64", "uint32",
                     "uint16", "uint8", "bool", "complex128"))
_SCALARS = (bool, int, float, str, type(None))


class StateFormatError(ValueError):
    """Bytes that are not a state of this format, or a graph it cannot hold."""


# a dataclass field with this metadata is not state (derived, or re-attached by its owner)
NOT_STATE = {"state": False}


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


# -- declared state (the vocabulary the models' state dataclasses are written in) ----------
@dataclass(frozen=True)
class Num:
    """A float in [lo, hi]; ``finite=False`` also admits nan and +-inf."""

    lo: float = -math.inf
    hi: float = math.inf
    finite: bool = True


@dataclass(frozen=True)
class Count:
    """An integer in [lo, hi]."""

    lo: int = -2 ** 53
    hi: int = 2 ** 53


@dataclass(frozen=True)
class Shape:
    """An array's shape: ints, or names that must agree across a record's arrays; its dtype,
    and whether nan and +-inf are admitted."""

    dims: tuple
    dtype: str = "float64"
    finite: bool = True


@dataclass(frozen=True)
class Text:
    """A string of at most ``max_len`` characters, one of ``choices`` if given."""

    max_len: int = 4096
    choices: Optional[tuple] = None


@dataclass(frozen=True)
class Items:
    """A list (or set) of at most ``max_len`` items."""

    max_len: int = 100_000


@dataclass(frozen=True)
class Keys:
    """A dict with exactly these string keys."""

    names: tuple


# common declarations (a plain float is any finite float)
NonNegative = Annotated[float, Num(0.0)]
Position = Annotated[float, Num(-1e7, 1e7)]          # [m, NED]: beyond any vehicle's range
MaybeNan = Annotated[float, Num(finite=False)]
Vec3 = Annotated[np.ndarray, Shape((3,))]


# -- the specs the declarations become ------------------------------------------------------
class _Ctx:
    """Encoding or decoding in progress: the array bytes, and the named dimensions in scope."""

    def __init__(self, blob=b""):
        self.parts, self.size, self.blob, self.dims = [], 0, blob, [{}]


def _fail(path, message):
    raise StateFormatError(f"{path or 'the state'}: {message}")


def _is_number(v):
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


class _NumSpec:
    def __init__(self, num):
        self.num = num

    def _check(self, x, path):
        if math.isnan(x) or math.isinf(x):
            if self.num.finite:
                _fail(path, f"{x} is not finite")
            if math.isnan(x):
                return x
        if not self.num.lo <= x <= self.num.hi:
            _fail(path, f"{x!r} is outside [{self.num.lo}, {self.num.hi}]")
        return x

    def encode(self, v, ctx, path):
        if not _is_number(v):
            _fail(path, f"a {type(v).__name__}, not a number")
        x = self._check(float(v), path)
        return repr(x) if not math.isfinite(x) else x

    def decode(self, j, ctx, path):
        if isinstance(j, str) and j in _NONFINITE:
            return self._check(_NONFINITE[j], path)
        if not isinstance(j, (int, float)) or isinstance(j, bool):
            _fail(path, f"expected a number, got {_kind(j)}")
        return self._check(float(j), path)


class _IntSpec:
    def __init__(self, count):
        self.count = count

    def _check(self, v, path):
        if not self.count.lo <= v <= self.count.hi:
            _fail(path, f"{v} is outside [{self.count.lo}, {self.count.hi}]")
        return v

    def encode(self, v, ctx, path):
        if not isinstance(v, (int, np.integer)) or isinstance(v, (bool, np.bool_)):
            _fail(path, f"a {type(v).__name__}, not an integer")
        return self._check(int(v), path)

    def decode(self, j, ctx, path):
        if not isinstance(j, int) or isinstance(j, bool):
            _fail(path, f"expected an integer, got {_kind(j)}")
        return self._check(j, path)


class _FlagSpec:
    def encode(self, v, ctx, path):
        if not isinstance(v, (bool, np.bool_)):
            _fail(path, f"a {type(v).__name__}, not a boolean")
        return bool(v)

    def decode(self, j, ctx, path):
        if not isinstance(j, bool):
            _fail(path, f"expected true or false, got {_kind(j)}")
        return j


class _TextSpec:
    def __init__(self, text):
        self.text = text

    def _check(self, v, path):
        if not isinstance(v, str):
            _fail(path, f"expected a string, got {_kind(v)}")
        if len(v) > self.text.max_len:
            _fail(path, f"a string of {len(v)} characters, more than {self.text.max_len}")
        if self.text.choices is not None and v not in self.text.choices:
            _fail(path, f"{v[:40]!r} is not one of {', '.join(self.text.choices)}")
        return v

    def encode(self, v, ctx, path):
        return self._check(v, path)

    def decode(self, j, ctx, path):
        return self._check(j, path)


class _EnumSpec:
    def __init__(self, cls):
        self.cls = cls
        self.values = {m.value: m for m in cls}

    def encode(self, v, ctx, path):
        if not isinstance(v, self.cls):
            _fail(path, f"a {type(v).__name__}, not a {self.cls.__name__}")
        return v.value

    def decode(self, j, ctx, path):
        # by value, among the declared enum's own members (a bool is not an int here)
        if isinstance(j, bool) or not isinstance(j, (int, str)) or j not in self.values:
            _fail(path, f"{_kind(j)} is not a {self.cls.__name__} "
                        f"({', '.join(repr(v) for v in self.values)})")
        return self.values[j]


class _ArraySpec:
    _KEYS = {"shape", "order", "offset", "nbytes"}

    def __init__(self, shape):
        if shape.dtype not in ("float64", "int64", "int32", "bool"):
            raise TypeError(f"arrays of {shape.dtype} are not state")
        self.shape, self.dtype = shape, np.dtype(shape.dtype)

    def _dims(self, actual, ctx, path):
        if len(actual) != len(self.shape.dims):
            _fail(path, f"shape {list(actual)} has {len(actual)} dimensions, not {len(self.shape.dims)}")
        scope = ctx.dims[-1]
        for n, want in zip(actual, self.shape.dims):
            if isinstance(want, str):
                if scope.setdefault(want, n) != n:
                    _fail(path, f"shape {list(actual)}: {want} = {n}, but {scope[want]} elsewhere "
                                "in the record")
            elif n != want:
                _fail(path, f"shape {list(actual)} is not {list(self.shape.dims)}")

    def _finite(self, a, path):
        if self.shape.finite and a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            _fail(path, "not finite")

    def encode(self, v, ctx, path):
        if not isinstance(v, np.ndarray) or v.dtype != self.dtype:
            _fail(path, f"a {type(v).__name__} {getattr(v, 'dtype', '')}, not an array of {self.dtype}")
        self._dims(v.shape, ctx, path)
        self._finite(v, path)
        # the memory order is kept: a product can round differently in another layout
        order = "F" if v.flags.f_contiguous and not v.flags.c_contiguous else "C"
        data = v.tobytes(order=order)
        ctx.parts.append(data)
        out = {"shape": list(v.shape), "order": order, "offset": ctx.size, "nbytes": len(data)}
        ctx.size += len(data)
        return out

    def decode(self, j, ctx, path):
        if not isinstance(j, dict) or set(j) != self._KEYS:
            _fail(path, f"expected an array entry {{{', '.join(sorted(self._KEYS))}}}, got {_kind(j)}")
        shape, order, lo, n = j["shape"], j["order"], j["offset"], j["nbytes"]
        if not (isinstance(shape, list) and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                                for s in shape)):
            _fail(path, "the shape is not a list of sizes")
        self._dims(shape, ctx, path)
        if order not in ("C", "F"):
            _fail(path, f"memory order {order!r} is not C or F")
        if not all(isinstance(k, int) and not isinstance(k, bool) for k in (lo, n)):
            _fail(path, "offset and nbytes must be integers")
        if n != math.prod(shape) * self.dtype.itemsize:
            _fail(path, f"{n} bytes for shape {shape} of {self.dtype}")
        if lo < 0 or lo + n > len(ctx.blob):
            _fail(path, "the array lies beyond the end of the state")
        a = np.frombuffer(ctx.blob, dtype=self.dtype, count=math.prod(shape), offset=lo)
        a = np.array(a.reshape(shape, order=order), order=order)
        self._finite(a, path)
        return a


class _NoneSpec:
    def encode(self, v, ctx, path):
        if v is not None:
            _fail(path, f"a {type(v).__name__} where nothing is declared")

    def decode(self, j, ctx, path):
        if j is not None:
            _fail(path, f"expected null, got {_kind(j)}")


class _OptionalSpec:
    def __init__(self, inner):
        self.inner = inner

    def encode(self, v, ctx, path):
        return None if v is None else self.inner.encode(v, ctx, path)

    def decode(self, j, ctx, path):
        return None if j is None else self.inner.decode(j, ctx, path)


class _ListSpec:
    def __init__(self, item, items, make=list):
        self.item, self.items, self.make = item, items, make

    def encode(self, v, ctx, path):
        if not isinstance(v, (list, tuple, set, frozenset)):
            _fail(path, f"a {type(v).__name__}, not a list")
        if len(v) > self.items.max_len:
            _fail(path, f"{len(v)} items, more than {self.items.max_len}")
        seq = sorted(v) if isinstance(v, (set, frozenset)) else v
        return [self.item.encode(x, ctx, f"{path}[{i}]") for i, x in enumerate(seq)]

    def decode(self, j, ctx, path):
        if not isinstance(j, list):
            _fail(path, f"expected a list, got {_kind(j)}")
        if len(j) > self.items.max_len:
            _fail(path, f"{len(j)} items, more than {self.items.max_len}")
        return self.make(self.item.decode(x, ctx, f"{path}[{i}]") for i, x in enumerate(j))


class _TupleSpec:
    def __init__(self, items):
        self.items = items

    def encode(self, v, ctx, path):
        if not isinstance(v, (tuple, list)) or len(v) != len(self.items):
            _fail(path, f"expected {len(self.items)} items")
        return [s.encode(x, ctx, f"{path}[{i}]") for i, (s, x) in enumerate(zip(self.items, v))]

    def decode(self, j, ctx, path):
        if not isinstance(j, list) or len(j) != len(self.items):
            _fail(path, f"expected a list of {len(self.items)} items, got {_kind(j)}")
        return tuple(s.decode(x, ctx, f"{path}[{i}]") for i, (s, x) in enumerate(zip(self.items, j)))


class _MapSpec:
    """A JSON object with exactly the given keys, each with its own spec: a fixed-key dict or a record."""

    def __init__(self, specs):
        self.specs = specs          # name -> spec (may be filled in later, for records)

    def _encode_fields(self, get, ctx, path):
        ctx.dims.append({})
        try:
            return {name: spec.encode(get(name), ctx, f"{path}.{name}" if path else name)
                    for name, spec in self.specs.items()}
        finally:
            ctx.dims.pop()

    def _decode_fields(self, j, ctx, path):
        if not isinstance(j, dict):
            _fail(path, f"expected an object, got {_kind(j)}")
        for name in j:
            if name not in self.specs:
                _fail(f"{path}.{name}" if path else name, "not a field of this state")
        ctx.dims.append({})
        try:
            out = {}
            for name, spec in self.specs.items():
                where = f"{path}.{name}" if path else name
                if name not in j:
                    _fail(where, "missing")
                out[name] = spec.decode(j[name], ctx, where)
            return out
        finally:
            ctx.dims.pop()

    def encode(self, v, ctx, path):
        if not isinstance(v, dict) or set(v) != set(self.specs):
            _fail(path, "not a dict of the declared keys")
        return self._encode_fields(v.__getitem__, ctx, path)

    def decode(self, j, ctx, path):
        return self._decode_fields(j, ctx, path)


class _RecordSpec(_MapSpec):
    """A dataclass: its state fields, by their declared types (see the module docstring)."""

    def __init__(self, cls):
        super().__init__(None)
        self.cls = cls

    def _fields(self):
        if self.specs is None:
            hints = typing.get_type_hints(self.cls, include_extras=True)
            self.specs = {}                   # set first: a record may (indirectly) hold itself
            self.specs.update({f.name: spec_for(hints[f.name]) for f in fields(self.cls)
                               if f.metadata.get("state", True)})
        return self.specs

    def encode(self, v, ctx, path):
        if type(v) is not self.cls:
            _fail(path, f"a {type(v).__name__}, not a {self.cls.__name__}")
        self._fields()
        return self._encode_fields(lambda name: getattr(v, name), ctx, path)

    def decode(self, j, ctx, path):
        self._fields()
        values = self._decode_fields(j, ctx, path)
        try:
            if self.cls.__dataclass_params__.init:
                obj = self.cls(**values)
            else:
                # a class with its own constructor (it plans, designs, ...): its declared data
                # fields are set, nothing else; its owner re-attaches what is derived
                obj = object.__new__(self.cls)
                for name, value in values.items():
                    object.__setattr__(obj, name, value)
        except StateFormatError:
            raise
        except Exception as exc:  # noqa: BLE001 - a dataclass's own checks, on bad values
            _fail(path, f"{type(exc).__name__}: {exc}")
        problem = state_problem(obj)
        if problem:
            _fail(path, problem)
        return obj


class _UnionSpec:
    def __init__(self, members):
        self.members = {cls.__name__: (cls, _record(cls)) for cls in members}

    def encode(self, v, ctx, path):
        entry = self.members.get(type(v).__name__)
        if entry is None or entry[0] is not type(v):
            _fail(path, f"a {type(v).__name__}, not one of {', '.join(self.members)}")
        return {"kind": type(v).__name__, "value": entry[1].encode(v, ctx, path)}

    def decode(self, j, ctx, path):
        if not isinstance(j, dict) or set(j) != {"kind", "value"}:
            _fail(path, f"expected {{kind, value}}, got {_kind(j)}")
        if not isinstance(j["kind"], str) or j["kind"] not in self.members:
            # compared with the declared members' names, never looked up
            _fail(path, f"kind {str(j['kind'])[:40]!r} is not one of {', '.join(self.members)}")
        return self.members[j["kind"]][1].decode(j["value"], ctx, f"{path}<{j['kind']}>")


def _kind(j):
    return "null" if j is None else type(j).__name__


_RECORDS = {}


def _record(cls):
    if cls not in _RECORDS:
        _RECORDS[cls] = _RecordSpec(cls)
    return _RECORDS[cls]


def spec_for(tp, meta=()):
    """The spec of a declared type (a type hint, with typing.Annotated metadata)."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is Annotated:
        return spec_for(args[0], tuple(args[1:]) + tuple(meta))

    def find(kind, default):
        return next((m for m in meta if isinstance(m, kind)), default)
    if origin is Union:
        members = [a for a in args if a is not type(None)]
        inner = (spec_for(members[0], meta) if len(members) == 1 else _UnionSpec(members))
        return _OptionalSpec(inner) if len(members) < len(args) else inner
    if origin in (list, set, frozenset):
        make = {list: list, set: set, frozenset: frozenset}[origin]
        return _ListSpec(spec_for(args[0]), find(Items, Items()), make)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return _ListSpec(spec_for(args[0]), find(Items, Items()), tuple)
        return _TupleSpec([spec_for(a) for a in args])
    if origin is dict:
        keys = find(Keys, None)
        if keys is None:
            raise TypeError(f"a dict in a state needs Keys(...): {tp}")
        return _MapSpec({k: spec_for(args[1]) for k in keys.names})
    if tp is type(None):
        return _NoneSpec()
    if tp is bool:
        return _FlagSpec()
    if tp is int:
        return _IntSpec(find(Count, Count()))
    if tp is float:
        return _NumSpec(find(Num, Num()))
    if tp is str:
        return _TextSpec(find(Text, Text()))
    if tp is np.ndarray:
        shape = find(Shape, None)
        if shape is None:
            raise TypeError("an array in a state needs its Shape(...)")
        return _ArraySpec(shape)
    if isinstance(tp, type) and issubclass(tp, Enum):
        return _EnumSpec(tp)
    if isinstance(tp, type) and is_dataclass(tp):
        return _record(tp)
    if isinstance(tp, (_MapSpec, _NumSpec, _IntSpec, _FlagSpec, _TextSpec, _ArraySpec, _OptionalSpec,
                       _ListSpec, _TupleSpec, _UnionSpec, _EnumSpec, _NoneSpec)):
        return tp                      # already a spec (a record composed at run time)
    raise TypeError(f"{tp!r} is not a state type")


def record_of(specs):
    """A spec for a dict of named fields, each a declared type (for states composed at run time)."""
    return _MapSpec({name: spec_for(tp) for name, tp in specs.items()})


def optional(tp):
    """The spec of None or the declared type ``tp`` (a type hint or a spec)."""
    return _OptionalSpec(spec_for(tp))


def state_problem(obj):
    """What is wrong across the fields of a decoded state (its ``state_problem`` method), or None."""
    check = getattr(type(obj), "state_problem", None)
    return check(obj) if callable(check) else None


# -- live objects and their declared state ----------------------------------------------------------
def snapshot(obj, state_type):
    """The declared state of ``obj``: ``state_type``'s fields read from its attributes of the same names."""
    return state_type(**{f.name: getattr(obj, f.name) for f in fields(state_type)})


def restore_into(obj, state):
    """Set each declared field of ``state`` as the attribute of the same name of ``obj``."""
    for f in fields(state):
        setattr(obj, f.name, getattr(state, f.name))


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
