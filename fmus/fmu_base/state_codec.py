# state_codec.py - the FMU state as declared plain data: versioned, checked field by field, never run
"""An explicit, versioned format for fmi2GetFMUstate / fmi2SerializeFMUstate.

Each stateful class declares its state as a dataclass of plain data: numbers,
numeric arrays, strings, enums (saved by value), and lists, tuples, optionals,
fixed-key dicts and unions of such dataclasses.  The declaration, not the
saved bytes, says what every field is::

    MAGIC (8 bytes) | version (uint16) | header length (uint32) | header (JSON, UTF-8) | array bytes

The header is ``{"fmu": <the FMU's class name>, "state": <the declared fields>}``.
An array is ``{"shape": [...], "order": "C" or "F", "offset": k, "nbytes": n}``
into the array bytes, in the dtype its declaration gives; a float that is not
finite is one of the strings ``"nan"``, ``"inf"``, ``"-inf"`` where its
declaration allows it; a union member is ``{"kind": <its class name>, "value":
{...}}``, the name compared with the union's own members.

Decoding follows the declaration and checks every field: its type, an
array's shape (named dimensions agree within a record) and dtype, a number's
range, a string's length and choices, a list's length, that a record has
exactly its declared fields; a class may add checks across its fields
(:func:`state_problem`).  Nothing in the bytes is looked up: no class,
function, method or module is found by name, no constructor but the declared
dataclass's own runs, and a method can never be shadowed (only declared data
fields are set).  Anything else is a :class:`StateFormatError` naming the field.
"""
from dataclasses import dataclass, fields, is_dataclass
from enum import Enum
import json
import math
import struct
import typing
from typing import Annotated, Any, Optional, Union

import numpy as np

__all__ = ["MAGIC", "VERSION", "StateFormatError", "Num", "Count", "Shape", "Text", "Items", "Keys",
           "Vec3", "NonNegative", "Position", "MaybeNan", "NOT_STATE", "spec_for", "record_of", "optional",
           "encode_state", "decode_state", "snapshot", "restore_into", "state_problem"]

MAGIC = b"AUVDKST\x00"
VERSION = 2
_HEAD = struct.Struct("<8sHI")
_NONFINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}
# a dataclass field with this metadata is not state (derived, or re-attached by its owner)
NOT_STATE = {"state": False}


class StateFormatError(ValueError):
    """Bytes that are not a state of this FMU, or a value its declaration does not hold."""


# -- what a declaration can say about a field (typing.Annotated metadata) ---------------------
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
            _fail(path, f"{_show(j)} is not a {self.cls.__name__} "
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


def _show(j):
    """A JSON value for a message: a scalar as itself (cut short), anything else by its kind."""
    return repr(j)[:40] if isinstance(j, (str, int, float)) else _kind(j)


_RECORDS = {}


def _record(cls):
    if cls not in _RECORDS:
        _RECORDS[cls] = _RecordSpec(cls)
    return _RECORDS[cls]


def spec_for(tp: Any, meta: tuple = ()) -> Any:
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


def record_of(specs: dict) -> Any:
    """A spec for a dict of named fields, each a declared type (for states composed at run time)."""
    return _MapSpec({name: spec_for(tp) for name, tp in specs.items()})


def optional(tp: Any) -> Any:
    """The spec of None or the declared type ``tp`` (a type hint or a spec)."""
    return _OptionalSpec(spec_for(tp))


def state_problem(obj: Any) -> Optional[str]:
    """What is wrong across the fields of a decoded state (its ``state_problem`` method), or None."""
    check = getattr(type(obj), "state_problem", None)
    return check(obj) if callable(check) else None


# -- the bytes --------------------------------------------------------------------------------
def encode_state(spec: Any, value: Any, fmu: str) -> bytes:
    """The bytes of ``value``, a state of the declared type ``spec`` of the FMU ``fmu``."""
    ctx = _Ctx()
    tree = {"fmu": fmu, "state": spec_for(spec).encode(value, ctx, "")}
    header = json.dumps(tree, separators=(",", ":"), allow_nan=False).encode()
    return _HEAD.pack(MAGIC, VERSION, len(header)) + header + b"".join(ctx.parts)


def _no_duplicates(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise StateFormatError(f"the key {key[:40]!r} appears twice")
        out[key] = value
    return out


def _no_constant(name):
    raise StateFormatError(f"{name} is not a JSON number")


def decode_state(data: bytes, spec: Any, fmu: str) -> Any:
    """The state of declared type ``spec`` saved in ``data`` by the FMU ``fmu``; raises
    StateFormatError, naming the field, for anything else."""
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
        tree = json.loads(header.decode("utf-8"), object_pairs_hook=_no_duplicates,
                          parse_constant=_no_constant)
    except StateFormatError:
        raise
    except (ValueError, RecursionError) as exc:       # bad UTF-8 or JSON, digits without end
        raise StateFormatError(f"unreadable header ({type(exc).__name__}: {str(exc)[:80]})") from None
    if not isinstance(tree, dict) or set(tree) != {"fmu", "state"}:
        raise StateFormatError("the header is not {fmu, state}")
    if tree["fmu"] != fmu:
        raise StateFormatError(f"a state of {str(tree['fmu'])[:40]!r}, not of {fmu}")
    return spec_for(spec).decode(tree["state"], _Ctx(data[_HEAD.size + n:]), "")


# -- live objects and their declared state ----------------------------------------------------------
def snapshot(obj: Any, state_type: type) -> Any:
    """The declared state of ``obj``: ``state_type``'s fields read from its attributes of the same names."""
    return state_type(**{f.name: getattr(obj, f.name) for f in fields(state_type)})


def restore_into(obj: Any, state: Any) -> None:
    """Set each declared field of ``state`` as the attribute of the same name of ``obj``."""
    for f in fields(state):
        setattr(obj, f.name, getattr(state, f.name))
