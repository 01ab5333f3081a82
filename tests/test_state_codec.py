"""The FMU state format: declared plain data, read back exactly, every field checked, nothing run.

Pure: no FMU is built.  Each refusal is asked to name the field, as the FMU's log line does.
"""
from dataclasses import dataclass, field
from enum import Enum
import json
import math
import struct
from typing import Annotated, Optional, Union

import numpy as np
import pytest

from auvdock_fmu_base.state_codec import (
    MAGIC,
    NOT_STATE,
    VERSION,
    Count,
    Items,
    Keys,
    MaybeNan,
    Shape,
    StateFormatError,
    Text,
    Vec3,
    decode_state,
    encode_state,
    restore_into,
    snapshot,
)

pytestmark = pytest.mark.unit

_HEAD = struct.Struct("<8sHI")


class Colour(Enum):
    RED = "red"
    BLUE = "blue"


@dataclass
class Leaf:
    a: float
    b: Annotated[int, Count(0, 9)]


@dataclass
class Other:
    c: str


@dataclass
class Record:
    """A bit of everything a declaration can say."""

    x: Vec3
    m: Annotated[np.ndarray, Shape(("n", "n"))]
    v: Annotated[np.ndarray, Shape(("n",), finite=False)]
    r: MaybeNan
    k: Annotated[int, Count(-5, 5)]
    flag: bool
    name: Annotated[str, Text(max_len=8, choices=("one", "two"))]
    colour: Colour
    maybe: Optional[float]
    pair: tuple[float, int]
    items: Annotated[list[Leaf], Items(3)]
    either: Union[Leaf, Other]
    table: Annotated[dict[str, float], Keys(("p", "q"))]
    derived: float = field(default=0.0, metadata=NOT_STATE)


def sample():
    return Record(x=np.array([0.1 + 0.2, -0.0, 1e-300]), m=np.asfortranarray(np.arange(4.0).reshape(2, 2)),
                  v=np.array([math.nan, math.inf]), r=-math.inf, k=-5, flag=True, name="two",
                  colour=Colour.BLUE, maybe=None, pair=(1.5, 3), items=[Leaf(2.0, 9), Leaf(-1.0, 0)],
                  either=Other("c"), table={"p": 1.0, "q": 2.0}, derived=7.0)


def tree_of(blob):
    _, _, n = _HEAD.unpack_from(blob)
    return json.loads(blob[_HEAD.size:_HEAD.size + n]), blob[_HEAD.size + n:]


def blob_of(tree, arrays, version=VERSION):
    head = json.dumps(tree).encode()
    return _HEAD.pack(MAGIC, version, len(head)) + head + arrays


def test_a_declared_state_comes_back_exactly_and_in_its_memory_order():
    s = sample()
    back = decode_state(encode_state(Record, s, "Toy"), Record, "Toy")
    assert back.x.tobytes() == s.x.tobytes()          # 0.1 + 0.2 and -0.0, bit for bit
    assert back.m.flags.f_contiguous and np.array_equal(back.m, s.m)
    assert np.isnan(back.v[0]) and back.v[1] == math.inf and back.r == -math.inf
    assert ((back.k, back.flag, back.name, back.colour, back.maybe, back.pair)
            == (-5, True, "two", Colour.BLUE, None, (1.5, 3)))
    assert back.items == s.items and back.either == Other("c") and back.table == s.table
    assert back.derived == 0.0                         # not state: its default, not the saved 7


def test_reordered_keys_read_the_same():
    blob = encode_state(Record, sample(), "Toy")
    tree, arrays = tree_of(blob)
    tree["state"] = dict(reversed(list(tree["state"].items())))
    back = decode_state(blob_of(tree, arrays), Record, "Toy")
    assert back.name == "two" and back.items == sample().items


def _refusal(change, arrays_change=None):
    """The message a decoding of the sample, changed by ``change(state_tree)``, is refused with."""
    tree, arrays = tree_of(encode_state(Record, sample(), "Toy"))
    change(tree["state"])
    if arrays_change:
        arrays = arrays_change(arrays)
    with pytest.raises(StateFormatError) as err:
        decode_state(blob_of(tree, arrays), Record, "Toy")
    return str(err.value)


@pytest.mark.parametrize("change, named", [
    (lambda s: s.update(k=6), "k: 6 is outside [-5, 5]"),
    (lambda s: s.update(k=1.0), "k: expected an integer"),
    (lambda s: s.update(k=True), "k: expected an integer"),
    (lambda s: s.update(flag=1), "flag: expected true or false"),
    (lambda s: s.update(r={"global": "builtins:exec"}), "r: expected a number, got dict"),
    (lambda s: s.update(name="three"), "name: 'three' is not one of one, two"),
    (lambda s: s.update(name="one" * 10), "name: a string of 30 characters"),
    (lambda s: s.update(colour="green"), "colour: 'green' is not a Colour"),
    (lambda s: s.update(maybe="nan"), "maybe: nan is not finite"),
    (lambda s: s.update(pair=[1.0]), "pair: expected a list of 2 items"),
    (lambda s: s["items"].extend([s["items"][0]] * 2), "items: 4 items, more than 3"),
    (lambda s: s["items"][1].update(b=10), "items[1].b: 10 is outside [0, 9]"),
    (lambda s: s.update(either={"kind": "Record", "value": {}}),
     "either: kind 'Record' is not one of Leaf, Other"),
    (lambda s: s.update(either={"kind": "Leaf", "value": {"c": "x"}}), "either<Leaf>.c: not a field"),
    (lambda s: s["table"].update(z=1.0), "table.z: not a field"),
    (lambda s: s.pop("flag"), "flag: missing"),
    (lambda s: s.update(__dict__={}), "__dict__: not a field of this state"),
    (lambda s: s.update(derived=7.0), "derived: not a field of this state"),
    (lambda s: s["x"].update(shape=[2]), "x: shape [2] is not [3]"),
    (lambda s: s["v"].update(shape=[3], nbytes=24), "v: shape [3]: n = 3, but 2 elsewhere in the record"),
    (lambda s: s["x"].update(offset=10 ** 9), "x: the array lies beyond the end of the state"),
    (lambda s: s["x"].update(nbytes=16), "x: 16 bytes for shape [3] of float64"),
    (lambda s: s["m"].update(order="A"), "m: memory order 'A' is not C or F"),
])
def test_a_field_of_the_wrong_type_shape_or_range_is_refused_by_name(change, named):
    assert named in _refusal(change)


def test_an_array_declared_finite_refuses_nan():
    assert "x: not finite" in _refusal(lambda s: None, lambda a: struct.pack("<d", math.nan) + a[8:])


@pytest.mark.parametrize("text, named", [
    ('{"fmu": "Toy", "state": {"k": 1, "k": 2}}', "the key 'k' appears twice"),
    ('{"fmu": "Toy", "state": NaN}', "NaN is not a JSON number"),
    ('{"fmu": "Toy", "state": ' + "1" * 5000 + "}", "unreadable header"),
    ('{"fmu": "Toy", "state": ' + "[" * 100000 + "]" * 100000 + "}", "unreadable header"),
    ('{"fmu": "Other", "state": {}}', "a state of 'Other', not of Toy"),
    ('[1, 2]', "the header is not {fmu, state}"),
])
def test_a_header_that_is_not_a_state_of_this_fmu_is_refused(text, named):
    head = text.encode()
    with pytest.raises(StateFormatError, match=named.replace("{", r"\{").replace("}", r"\}")):
        decode_state(_HEAD.pack(MAGIC, VERSION, len(head)) + head, Record, "Toy")


def test_object_graph_attack_blobs_are_refused_without_a_lookup():
    """The global lookup and partial(exec) of an object-graph format, as version 1 and as version 2
    entries: refused, and nothing named is looked up or run."""
    exec_global = {"global": "auvdock_fmu_base.state_codec:json.codecs.builtins.exec"}
    partial = {"id": 1, "partial": exec_global, "args": {"tuple": ["raise SystemExit('ran')"]},
               "keywords": {"id": 2, "dict": []}}
    v1 = {"id": 0, "dict": [["_advance_plan", partial]]}
    with pytest.raises(StateFormatError, match="version 1; this FMU reads version 2"):
        decode_state(blob_of(v1, b"", version=1), Record, "Toy")
    os_system = {"global": "auvdock_fmu_base.state_codec:np._pytesttester.os.system"}
    for entry in (exec_global, partial, os_system):
        for name in ("either", "r", "items", "x"):
            assert name in _refusal(lambda s, name=name, entry=entry: s.update({name: entry}))
    assert "_advance_plan: not a field" in _refusal(lambda s: s.update(_advance_plan=partial))


def test_a_cross_field_check_of_the_declaration_is_applied():
    @dataclass
    class Span:
        lo: float
        hi: float

        def state_problem(self):
            return None if self.lo <= self.hi else f"lo {self.lo} above hi {self.hi}"
    with pytest.raises(StateFormatError, match="lo 2.0 above hi 1.0"):
        decode_state(encode_state(Span, Span(2.0, 1.0), "Toy"), Span, "Toy")


def test_a_value_its_declaration_does_not_hold_is_not_saved():
    s = sample()
    s.x = np.array([1.0, math.nan, 0.0])
    with pytest.raises(StateFormatError, match="x: not finite"):
        encode_state(Record, s, "Toy")


def test_snapshot_and_restore_go_by_the_declared_names():
    class Live:
        def __init__(self):
            self.a, self.b, self.hidden = 1.0, 2, "kept"
    live = Live()
    state = snapshot(live, Leaf)
    assert state == Leaf(1.0, 2)
    restore_into(live, Leaf(5.0, 3))
    assert (live.a, live.b, live.hidden) == (5.0, 3, "kept")
