"""The Python bindings give the same answers as the `lure` command on every recorded run.

crates/lure-cli/tests/golden/*.json.out hold the binary's JSON output (and exit status) for every
command on every example file, recorded before the bindings existed. Each case here reads the same
example file, calls the same computation through Python, and compares every field the binding
reports with the record: numbers to 1e-9 relative (the same code computes both), strings and
booleans exactly. Where the command failed, the binding must raise: ValueError for exit 2 (bad
input), LureError for exit 1 (a numerical failure).
"""
import json
import math
import os
import re
import shlex

import pytest

import lure

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = pytest.importorskip("tomli")

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
GOLDEN = os.path.join(ROOT, "crates", "lure-cli", "tests", "golden")

# Report fields of the command that the bindings do not give (with the reason).
OMITTED = {
    # `lure plant`: accuracy diagnostics of the text report.
    "rhp_poles", "form", "pole_error_bounds", "zero_error_bounds", "poles_accurate", "zeros_accurate",
    "crossings_accurate", "notes",
    # `lure portrait`: per-equilibrium tolerances, the natures list, family details, one-sided
    # eigenvalues of kinks (the bindings give kind, eigenvalues, nature).
    "eigenvalue_tolerance", "zero_tolerance", "equilibrium_curve_natures", "amplitude_range", "encloses",
    "one_sided_eigenvalues", "log_multiplier",
    "log_multiplier_error",
}


def load(name):
    with open(os.path.join(GOLDEN, name), encoding="utf-8") as f:
        text = f.read()
    head, rest = text.split("\n", 1)
    status = int(re.match(r"exit: Some\((\d+)\)", rest).group(1))
    stdout = rest.split("--- stdout\n", 1)[1].split("--- stderr\n", 1)[0]
    return head[len("$ lure "):], status, (json.loads(stdout) if status == 0 else None)


def toml_file(rel):
    with open(os.path.join(ROOT, rel), "rb") as f:
        return tomllib.load(f)


def roots(lst):
    """The command's root lists: [re, im] stands for the pair re ± j im."""
    out = []
    for r in lst:
        if isinstance(r, list):
            out.append(complex(r[0], r[1]))
            if r[1] != 0:
                out.append(complex(r[0], -r[1]))
        else:
            out.append(r)
    return out


def plant_of(doc):
    p = doc["plant"]
    d = p.get("delay")
    if "num" in p:
        return {"num": p["num"], "den": p["den"], **({"delay": d} if d is not None else {})}
    return lure.zpk(roots(p.get("zeros", [])), roots(p["poles"]), p.get("gain", 1.0), delay=d or 0.0)


def element_of(doc):
    t = dict(doc["nonlinearity"])
    return lure.Element(t.pop("kind"), **t)


def system_of(doc):
    s, w = doc["system"], doc.get("window", {})
    window = (tuple(w.get("x1", (-5, 5))), tuple(w.get("x2", (-5, 5))))
    return (s["x1"], s["x2"]), window


def nstate_run(cmd, args, doc):
    """`lure equilibria` / `lure linearise` on an n-state system file."""
    sys_ = doc["system"]
    states = [sys_["x%d" % (k + 1)] for k in range(len(sys_))]
    inputs = [doc["inputs"]["u%d" % (k + 1)] for k in range(len(doc.get("inputs", {})))] or None
    outputs = [doc["outputs"]["y%d" % (k + 1)] for k in range(len(doc.get("outputs", {})))] or None
    parameters = doc.get("parameters") or None
    if cmd == "equilibria":
        w = doc.get("window")
        window = None if w is None else [tuple(w["x%d" % (k + 1)]) for k in range(len(states))]
        max_boxes = doc.get("equilibria", {}).get("max_boxes")
        return lure.equilibria(states, window, inputs, parameters, max_boxes).to_dict()
    at = dict(kv.split("=") for kv in args[args.index("--at") + 1].split(","))
    return lure.linearise(states, {k: float(v) for k, v in at.items()}, inputs, outputs, parameters).to_dict()


def rows(text):
    return [[float(x) for x in r.split(",")] for r in text.split(";")]


def run(line):
    """The binding's report (a dict) for one command line of the record (its arguments joined
    with spaces)."""
    if line.startswith("df "):
        element = line[len("df "):line.index(" --amplitudes")]
        args = line[line.index(" --amplitudes"):].split()
    else:
        args = shlex.split(line)
    cmd = "df" if line.startswith("df ") else args[0]
    if cmd == "df":
        amps = [float(a) for a in args[args.index("--amplitudes") + 1].split(",")]
        if "--bias" in args:
            b = float(args[args.index("--bias") + 1])
            n1, mean = lure.dual_input(element, amps, b)
            return {"kind": lure.Element.parse(element).kind, "method": "dual-input",
                    "points": [{"amplitude": a, "bias": b, "n": {"re": n, "im": 0.0}, "mean": m}
                               for a, n, m in zip(amps, n1, mean)]}
        method = args[args.index("--method") + 1]
        n = lure.describing_function(element, amps, method=method)
        e = lure.Element.parse(element)
        points = [{"amplitude": a, "n": {"re": z.real, "im": z.imag}} for a, z in zip(amps, n)]
        if not e.odd and not e.has_memory:
            # The output's mean for an element that is not odd: the dual-input function at B = 0.
            for p, m in zip(points, lure.dual_input(e, amps, 0.0)[1]):
                p["mean"] = m
        return {"kind": e.kind, "method": method, "points": points}
    if cmd == "lyap":
        q = rows(args[args.index("--q") + 1]) if "--q" in args else None
        return lure.lyap(rows(args[args.index("--a") + 1]), q).to_dict()
    if cmd == "design":
        doc = toml_file(args[2])
        method = args[1]
        if method == "sliding":
            s = dict(doc["sliding"])
            if "lambda" in s:
                s["lam"] = s.pop("lambda")
            return lure.design.sliding(plant_of(doc), **s).to_dict()
        if method == "antiwindup":
            c, a = doc["controller"], doc["actuator"]
            return lure.design.antiwindup(plant_of(doc), c["kp"], c["ti"], a["min"], a["max"],
                                          **{k: v for k, v in c.items() if k in ("td", "n")},
                                          **doc.get("antiwindup", {})).to_dict()
        if method == "autotune":
            return lure.design.autotune(plant_of(doc), **doc.get("relay", {})).to_dict()
        if method == "compensate":
            return lure.design.compensate(plant_of(doc), element_of(doc), **doc.get("compensate", {})).to_dict()
        # Gain scheduling (an n-state plant and a [schedule] table) has no binding yet.
        pytest.skip("design %s: no binding yet" % method)
    doc = toml_file(args[1])
    if cmd == "plant":
        return lure.plant(plant_of(doc)).to_dict()
    if cmd == "analyze":
        return lure.analyze(plant_of(doc), element_of(doc)).to_dict()
    if cmd == "sector":
        return lure.sector(plant_of(doc), element=element_of(doc)).to_dict()
    if cmd == "simulate" and "--x0" in args:
        # The response of a system file (--x0) has no binding yet: lure.simulate takes a loop.
        pytest.skip("simulate of a system file (--x0): the binding takes a loop")
    if cmd == "simulate":
        return lure.simulate(plant_of(doc), element_of(doc), **doc.get("simulation", {})).to_dict()
    if "forcing" in doc:
        # The bindings take autonomous systems: a periodically forced file ([forcing], its
        # forced orbits and Poincaré section; refused by vdot, roa and equilibria) is not bound yet.
        pytest.skip("%s of a periodically forced system: the bindings take autonomous systems only" % cmd)
    if cmd in ("equilibria", "linearise"):
        return nstate_run(cmd, args, doc)
    if sorted(doc["system"]) != ["x1", "x2"]:
        # lure.portrait, lure.vdot and lure.roa take a planar system (f1, f2): a file with
        # another number of states cannot be given to them (n-state vdot has no binding yet).
        pytest.skip("%s of a %d-state system: the binding takes planar systems only" % (cmd, len(doc["system"])))
    system, window = system_of(doc)
    if cmd == "portrait":
        return lure.portrait(system, window).to_dict()
    if cmd == "vdot":
        # The record joins the arguments with spaces: the expression runs to --json.
        i = args.index("--v") + 1
        v = " ".join(args[i:args.index("--json")] if "--json" in args else args[i:])
        return lure.vdot(system, v, window).to_dict()
    if cmd == "roa":
        return lure.roa(system, window, doc.get("lyapunov", {}).get("p")).to_dict()
    raise AssertionError("no binding for %r" % (args,))


def compare(want, got, path, missing):
    """Every field of the record `want` that the binding reports equals it in `got`."""
    if isinstance(want, dict):
        assert isinstance(got, dict), "%s: %r is not a dict" % (path, got)
        for k, v in want.items():
            if k not in got:
                missing.add(k)
                continue
            compare(v, got[k], path + "." + k, missing)
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), "%s: lengths %d vs %s" % (
            path, len(want), len(got) if isinstance(got, list) else got)
        for i, (a, b) in enumerate(zip(want, got)):
            compare(a, b, "%s[%d]" % (path, i), missing)
    elif want is None:
        # The command writes null for an unbounded number; the bindings give math.inf.
        assert got is None or (isinstance(got, float) and math.isinf(got)), "%s: %r is not null" % (path, got)
    elif isinstance(want, bool) or isinstance(want, str):
        assert got == want, "%s: %r != %r" % (path, got, want)
    else:
        assert isinstance(got, (int, float)) and not isinstance(got, bool), "%s: %r is not a number" % (path, got)
        assert got == pytest.approx(want, rel=1e-9, abs=1e-300), "%s: %r != %r" % (path, got, want)


CASES = sorted(f for f in os.listdir(GOLDEN) if f.endswith(".json.out"))


def test_every_command_is_covered():
    assert len(CASES) >= 100


@pytest.mark.parametrize("name", CASES)
def test_same_report_as_the_command(name):
    args, status, want = load(name)
    if args.startswith(("forced ", "branch ")):
        # The bindings' forced() and branch() give the describing-function part (checked
        # against closed forms and mpmath in test_nstate_forced.py); the command's records also
        # hold its exact forced orbits and grid limits, which are not bound yet.
        pytest.skip("%s: the binding returns the describing-function part only" % args.split()[0])
    if status == 0:
        got = run(args)
        missing = set()
        compare(want, got, name, missing)
        assert missing <= OMITTED, "fields of the command's report missing from the binding: %s" % (missing - OMITTED)
    else:
        expected = ValueError if status == 2 else lure.LureError
        with pytest.raises(expected):
            run(args)
