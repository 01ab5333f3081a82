"""Random mutations of valid FMU states, set through fmpy on the built FMUs.

Run:  python bench/bench_state_fuzz.py [--mutations 10000] [--fmu SmcController ...] [--build DIR]
                                      [--seed 1] [--json OUT]

Each FMU is driven with the inputs it is given in a navigated docking run (the
controller with a small planning budget per step, so that a plan is pending),
and its state is saved at several points (a plan pending, a path flown, stage
2, docked).  Each mutation of one of these states (bytes flipped, the blob
truncated, a JSON value replaced by another of any type or by a payload that
the old format would have run, a key dropped, added or repeated, an array's
entry or bytes changed, the keys reordered, another FMU's state) is handed to
fmi2DeSerializeFMUstate and fmi2SetFMUstate, and the FMU is stepped; then the
valid state is set again and stepped.  Measured: 10,000 per FMU, every FMU, in
4.8 min on a 2-core machine (Navigation 10 ms a mutation, the SMC 9 ms, the
others 1-5 ms); the suite runs 500 per FMU (tests/test_fmu_state_fuzz.py).

It fails (exit status 1) if any call returns fmi2Fatal, if a payload's code ran
(it would create a marker file), if the valid state, set after a mutation,
does not step to the same outputs bit for bit, if a reordering of the keys is
refused or steps differently, or if a refusal's log line does not say why.  A
crash ends the process: run it in a process of its own.
"""
import argparse
import json
import math
from pathlib import Path
import random
import struct
import sys
import tempfile
import time

H = 0.1
FMUS = {"AuvPlant": ("docking-nav", "plant"), "SmcController": ("docking-nav", "controller"),
        "Launcher": ("docking-nav", "launcher"), "Navigation": ("docking-nav", "navigation"),
        "PidController": ("docking-nav-pid", "controller")}
SAVED_AT = (1, 20, 45, 70)          # extra steps after the first pending plan at which states are saved
_HEAD = struct.Struct("<8sHI")


def recording(ssp, seconds=10.0):
    """name -> (parameters, inputs per step) of every component of the system ``ssp``, as fed in
    a run of it (the controller planning 2 units per step)."""
    from auvdock.master import SimulationSettings, simulate
    from auvdock.ssp import read_ssp
    system = read_ssp(ssp)
    overrides = {"controller.slice_work": 2}
    res = simulate(system, SimulationSettings(stop_time=seconds, parameters=overrides))
    n = len(res) - 1
    out = {}
    for comp in system.components:
        feeds = {c.end_connector: f"{c.start_element}.{c.start_connector}"
                 for c in system.connections if c.end_element == comp.name}
        params = dict(comp.parameters)
        params.update({k.split(".", 1)[1]: v for k, v in overrides.items() if k.startswith(comp.name + ".")})
        out[comp.name] = (params, [{i: float(res[s][k]) for i, s in feeds.items()} for k in range(n)],
                          [float(res["controller.planning"][k + 1]) for k in range(n)])
    return out


def payloads(marker):
    """What the old format decoded into code: a global looked up by name, a partial of exec,
    an object of the FMU's own classes whose dict shadows a method."""
    code = f"open({str(marker)!r}, 'w').close()"
    ex = {"global": "auvdock_fmu_base.state_codec:json.codecs.builtins.exec"}
    part = {"id": 9001, "partial": ex, "args": {"tuple": [code]}, "keywords": {"id": 9002, "dict": []}}
    return [ex, {"global": "auvdock_fmu_base.state_codec:np._pytesttester.os.system"}, part,
            {"id": 9003, "object": "auvdock_guidance.guidance:DockingGuidance",
             "state": {"id": 9004, "dict": [["_advance_plan", part]]}},
            {"kind": "PathHold", "value": part}, {"_advance_plan": part}]


class Mutator:
    """Random changes of a state blob (see the module docstring); each returns (class, bytes)."""

    def __init__(self, rng, marker, names):
        self.rng, self.payloads, self.names = rng, payloads(marker), names

    def __call__(self, blob):
        kinds = ("flip", "truncate", "value", "payload", "drop", "add", "repeat", "array", "array_bytes",
                 "reorder", "header", "foreign")
        kind = self.rng.choice(kinds)
        return kind, getattr(self, kind)(bytearray(blob))

    # -- on the bytes
    def flip(self, b):
        for _ in range(self.rng.randint(1, 8)):
            i = self.rng.randrange(len(b))
            b[i] ^= self.rng.randint(1, 255)
        return bytes(b)

    def truncate(self, b):
        return bytes(b[:self.rng.randrange(len(b))])

    def header(self, b):
        magic, version, n = _HEAD.unpack_from(b)
        field = self.rng.choice(("magic", "version", "length"))
        if field == "magic":
            magic = bytes(self.rng.randrange(256) for _ in range(8))
        elif field == "version":
            version = self.rng.choice((0, 1, 3, 65535))
        else:
            n = self.rng.choice((0, n - 1, n + 1, 2 ** 32 - 1))
        return _HEAD.pack(magic, version, n) + bytes(b[_HEAD.size:])

    def foreign(self, b):
        version, tree, arrays = self._split(b)
        tree["fmu"] = self.rng.choice([n for n in self.names if n != tree["fmu"]])
        return self._join(version, tree, arrays)

    # -- on the JSON header
    def _split(self, b):
        _, version, n = _HEAD.unpack_from(b)
        return version, json.loads(bytes(b[_HEAD.size:_HEAD.size + n])), bytes(b[_HEAD.size + n:])

    @staticmethod
    def _join(version, tree, arrays, text=None):
        head = (text if text is not None else json.dumps(tree, separators=(",", ":"))).encode()
        return _HEAD.pack(b"AUVDKST\x00", version, len(head)) + head + arrays

    def _nodes(self, tree):
        """(container, key) of every value in the tree."""
        out, stack = [], [tree]
        while stack:
            node = stack.pop()
            items = (node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list)
                     else ())
            for k, v in items:
                out.append((node, k))
                stack.append(v)
        return out

    def _values(self, old):
        r = self.rng
        return r.choice([0, -1, 1, 2, 0.5, -0.0, 1e-300, 1e308, -1e308, 2 ** 63, -2 ** 63, 10 ** 40, "nan",
                         "inf", "-inf", "", "x" * r.choice((1, 5000, 20000)), [], {}, None, True, False,
                         [1, 2, 3],
                         {"kind": "LineHold", "value": {}}, {"shape": [3], "order": "C", "offset": 0,
                                                           "nbytes": 24},
                         old * 1.000001 if isinstance(old, float) else old,
                         old + 1 if isinstance(old, int) and not isinstance(old, bool) else old,
                         r.uniform(-1e3, 1e3), r.randint(-10 ** 6, 10 ** 6)])

    def value(self, b):
        version, tree, arrays = self._split(b)
        node, key = self.rng.choice(self._nodes(tree))
        node[key] = self._values(node[key])
        return self._join(version, tree, arrays)

    def payload(self, b):
        version, tree, arrays = self._split(b)
        node, key = self.rng.choice(self._nodes(tree))
        node[key] = self.rng.choice(self.payloads)
        return self._join(version, tree, arrays)

    def drop(self, b):
        version, tree, arrays = self._split(b)
        dicts = [n[k] for n, k in self._nodes(tree) if isinstance(n[k], dict) and n[k]]
        d = self.rng.choice(dicts)
        del d[self.rng.choice(list(d))]
        return self._join(version, tree, arrays)

    def add(self, b):
        version, tree, arrays = self._split(b)
        dicts = [tree] + [n[k] for n, k in self._nodes(tree) if isinstance(n[k], dict)]
        d = self.rng.choice(dicts)
        d[self.rng.choice(("_advance_plan", "step", "__class__", "__dict__", "extra"))] = \
            self.rng.choice(self.payloads + [1])
        return self._join(version, tree, arrays)

    def repeat(self, b):
        version, tree, arrays = self._split(b)
        text = json.dumps(tree, separators=(",", ":"))
        i = text.find('":', self.rng.randrange(len(text)))
        if i < 0:
            return self.flip(b)
        start = text.rfind('"', 0, i) + 1
        key = text[start - 1:i + 1]         # "name"
        # the same key again, first in its object: {"k":1,...} -> {"k":0,"k":1,...}
        brace = text.rfind("{", 0, start)
        return self._join(version, None, arrays, text[:brace + 1] + key + ":0," + text[brace + 1:])

    def array(self, b):
        version, tree, arrays = self._split(b)
        entries = [n[k] for n, k in self._nodes(tree) if isinstance(n[k], dict) and "nbytes" in n[k]]
        if not entries:
            return self.value(b)
        e = self.rng.choice(entries)
        key = self.rng.choice(("shape", "order", "offset", "nbytes"))
        e[key] = self.rng.choice({"shape": ([], [0], [1], [3, 3], [2 ** 20], [10 ** 12, 10 ** 12], [-1],
                                            ["3"]),
                                  "order": ("F", "C", "A", "", None),
                                  "offset": (0, -8, 8, len(arrays), 2 ** 62, 1.5),
                                  "nbytes": (0, 8, e["nbytes"] + 8, -8, 2 ** 62)}[key])
        return self._join(version, tree, arrays)

    def array_bytes(self, b):
        version, tree, arrays = self._split(b)
        a = bytearray(arrays)
        if len(a) >= 8:
            for _ in range(self.rng.randint(1, 4)):
                i = 8 * self.rng.randrange(len(a) // 8)
                a[i:i + 8] = struct.pack("<d", self.rng.choice((math.nan, math.inf, -1e300, 0.0, 1e9)))
        return self._join(version, tree, bytes(a))

    def reorder(self, b):
        version, tree, arrays = self._split(b)

        def shuffled(node):
            if isinstance(node, dict):
                items = list(node.items())
                self.rng.shuffle(items)
                return {k: shuffled(v) for k, v in items}
            if isinstance(node, list):
                return [shuffled(v) for v in node]
            return node
        return self._join(version, shuffled(tree), arrays)


def fuzz(fmu_path, params, inputs, planning, mutations, seed, workdir):
    """Mutate states of one FMU; returns the summary (see the module docstring)."""
    from auvdock.fmu_instance import FMICallException, FmuInstance
    marker = Path(workdir) / f"ran-{Path(fmu_path).stem}"
    inst = FmuInstance("fuzz", fmu_path)
    inst.instantiate(0.0)
    inst.fmu.setupExperiment(startTime=0.0)
    inst.set_values(params, 0.0)
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    outputs = inst.names("output")
    get = inst.getter(outputs)
    first = next((k for k, p in enumerate(planning) if p), 0)
    saves = sorted({min(first + dk, len(inputs) - 1) for dk in SAVED_AT})
    bases = []
    for k in range(saves[-1] + 1):
        if k in saves:
            blob = bytes(inst.fmu.serializeFMUstate(inst.fmu.getFMUstate()))
            bases.append((k, blob))
        inst.set_values(inputs[k], k * H)
        inst.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
    # each valid state, stepped once: the reference
    refs = []
    for k, blob in bases:
        inst.fmu.setFMUstate(inst.fmu.deSerializeFMUstate(blob))
        inst.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        refs.append(get((k + 1) * H))
    inst.new_messages()
    rng = random.Random(seed)
    mutate = Mutator(rng, marker, sorted(FMUS))
    counts, problems, examples, fatal = {}, [], {}, 0
    start = time.perf_counter()
    for i in range(mutations):
        b = i % len(bases)
        k, good = bases[b]
        kind, blob = mutate(good)
        row = counts.setdefault(kind, {"refused": 0, "taken": 0, "step_ok": 0, "step_discard": 0,
                                       "step_error": 0})
        status = {}
        for what, fn in (("set", lambda blob=blob: inst.fmu.setFMUstate(inst.fmu.deSerializeFMUstate(blob))),
                         ("step", lambda k=k: inst.fmu.doStep(currentCommunicationPoint=k * H,
                                                              communicationStepSize=H))):
            try:
                fn()
                status[what] = 0
            except FMICallException as exc:
                status[what] = exc.status
            if status[what] == 4:
                fatal += 1
                problems.append(f"mutation {i} ({kind}): fmi2Fatal from {what}")
            if what == "set":
                msgs = inst.new_messages()
                refused = [m for m in msgs if "fmi2SetFMUstate: refused" in m]
                row["refused" if refused else "taken"] += 1
                if refused:
                    reason = refused[0].split("the state is kept: ", 1)[-1]
                    examples.setdefault(kind, reason[:160])
                    if len(reason) < 8:
                        problems.append(f"mutation {i} ({kind}): refused without a reason: {refused[0]}")
        row[{0: "step_ok", 1: "step_ok", 2: "step_discard"}.get(status["step"], "step_error")] += 1
        if fatal:
            break
        # the valid state again: taken, and stepped to the same outputs bit for bit
        inst.fmu.setFMUstate(inst.fmu.deSerializeFMUstate(good))
        inst.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        again = get((k + 1) * H)
        inst.new_messages()
        if again != refs[b]:
            problems.append(f"mutation {i} ({kind}): the valid state, set after it, stepped differently")
        if kind == "reorder" and (refused or status["step"] != 0):
            problems.append(f"mutation {i}: the keys reordered were refused or did not step")
        if marker.exists():
            problems.append(f"mutation {i} ({kind}): a payload's code ran")
            break
    inst.close()
    return {"fmu": Path(fmu_path).stem, "mutations": i + 1, "seconds": round(time.perf_counter() - start, 1),
            "states": [k for k, _ in bases], "state_bytes": [len(g) for _, g in bases], "fatal": fatal,
            "code_ran": marker.exists(), "counts": counts, "refusals": examples, "problems": problems[:20]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mutations", type=int, default=10_000, help="per FMU (default 10000)")
    ap.add_argument("--fmu", action="append", choices=sorted(FMUS), help="default: every FMU")
    ap.add_argument("--build", help="a folder of built FMUs and SSPs (default: build them)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", help="write the summary here")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="auvdock_fuzz_") as tmp:
        if args.build:
            build = Path(args.build)
        else:
            from auvdock.scenarios import build_all
            build = Path(tmp) / "build"
            build_all(build, scenarios=["docking-nav", "docking-nav-pid"])
        records = {ssp: recording(build / f"{ssp}.ssp") for ssp in {s for s, _ in FMUS.values()}}
        summaries = []
        for fmu in args.fmu or sorted(FMUS):
            ssp, comp = FMUS[fmu]
            params, inputs, planning = records[ssp][comp]
            summary = fuzz(build / f"{fmu}.fmu", params, inputs, planning, args.mutations, args.seed, tmp)
            summaries.append(summary)
            print(json.dumps(summary), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(summaries, indent=1))
    bad = [s for s in summaries if s["fatal"] or s["code_ran"] or s["problems"]]
    return 1 if bad else 0


if __name__ == "__main__":
    # pythonfmu 0.7.0's exit-time destructor reads freed memory (auvdock.cli.console): once the
    # summary is out, leave without the exit handlers
    import os
    status = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)
