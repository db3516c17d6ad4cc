#!/usr/bin/env python3
"""Fuzz the building readers: mutated IFC files and BIRS XML databases.

Every case must end in a valid model (one the BIRS XML writer accepts and the planner can be
built on) or a ``BuildingError`` whose message names the file. A traceback, a crash of the
interpreter or a hang is a finding: a case that burns more than ``--case-timeout`` s of CPU
(an endless loop), or that gets no answer in ``WALL_LIMIT_FACTOR`` times that of wall time
(a deadlock). CPU time, not wall time, so a busy machine does not turn a slow case into a
"hang". Cases run in a worker subprocess, so a crash inside ifcopenshell (native code) is
caught and counted, not fatal. With a seed and a case count the run is the same every time.

    tests/fuzz_building.py --cases 40 --seed 1          # what make test runs (via pytest)
    tests/fuzz_building.py --seconds 3600 --seed 7 -v   # a long hunt

Exit status 1 when there is any finding.
"""
import argparse
import json
import os
import random
import re
import subprocess
import sys
import tempfile
import time

from lxml import etree

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
from proc_tree import tree_cpu_seconds  # noqa: E402  (the reader may parse in a child of its own)

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
SAMPLE_IFC = os.path.join(ROOT, "src", "birs_planner", "data", "sample_floor.ifc")
SHARED_IFC = os.path.join(ROOT, "..", "shared", "data", "ifc")
CASE_TIMEOUT_S = 20.0  #: CPU seconds of a case before it is a hang
WALL_LIMIT_FACTOR = 6.0  #: wall seconds (times CASE_TIMEOUT_S) of a case that burns no CPU

ENTITY_LINE = re.compile(rb"^#(\d+)\s*=\s*([A-Z0-9_]+)\s*\((.*)\);\s*$")
REFERENCE = re.compile(rb"#\d+")
WRONG_TYPES = (b"IFCCARTESIANPOINT", b"IFCWALL", b"IFCSPACE", b"IFCDOOR", b"IFCPROPERTYSET", b"IFCLABEL",
               b"IFCOWNERHISTORY", b"IFCNOTATYPE")
WRONG_VALUES = (b"'text'", b"1.E400", b"-1.E400", b"$", b"*", b".T.", b"()", b"#0", b"#999999999", b"((1.,2.),(3.))",
                b"1.7976931348623157E308", b"'\\X2\\D800\\X0\\'", b"-0.")
XML_VALUES = ("NaN", "nan", "inf", "-inf", "1e308", "-1e400", "1e999", "", "abc", "-1", "0", "9" * 400,
              "\u202e\U0001d518nicode", "2026-13-45", "true", "0x10", " 1 ", "1,5")


# -- mutations: (name, bytes) -> bytes ---------------------------------------------------------------
def truncate(rng, data):
    return data[:rng.randrange(len(data))]


def flip_bytes(rng, data):
    out = bytearray(data)
    for _ in range(rng.randint(1, 8)):
        out[rng.randrange(len(out))] ^= 1 << rng.randrange(8)
    return bytes(out)


def delete_lines(rng, data):
    lines = data.split(b"\n")
    for _ in range(rng.randint(1, 5)):
        del lines[rng.randrange(len(lines))]
    return b"\n".join(lines)


def _entity_lines(lines):
    return [i for i, line in enumerate(lines) if ENTITY_LINE.match(line.strip())]


def break_reference(rng, data):
    """Point one reference of one entity at an id that does not exist, or at a wrong entity."""
    lines = data.split(b"\n")
    candidates = [i for i in _entity_lines(lines) if REFERENCE.search(lines[i].split(b"=", 1)[1])]
    i = rng.choice(candidates)
    head, args = lines[i].split(b"=", 1)
    refs = list(REFERENCE.finditer(args))
    ref = rng.choice(refs)
    target = rng.choice([b"#999999999", b"#" + str(rng.randint(1, 5000)).encode(), head.strip()])  # or itself
    lines[i] = head + b"=" + args[:ref.start()] + target + args[ref.end():]
    return b"\n".join(lines)


def wrong_type(rng, data):
    """Change an entity's class, or one of its arguments to a value of another type."""
    lines = data.split(b"\n")
    i = rng.choice(_entity_lines(lines))
    m = ENTITY_LINE.match(lines[i].strip())
    if rng.random() < 0.4:
        lines[i] = b"#" + m.group(1) + b"=" + rng.choice(WRONG_TYPES) + b"(" + m.group(3) + b");"
    else:
        args = _split_args(m.group(3))
        if args:
            args[rng.randrange(len(args))] = rng.choice(WRONG_VALUES)
            lines[i] = b"#" + m.group(1) + b"=" + m.group(2) + b"(" + b",".join(args) + b");"
    return b"\n".join(lines)


def duplicate_id(rng, data):
    lines = data.split(b"\n")
    entity = _entity_lines(lines)
    i, j = rng.choice(entity), rng.choice(entity)
    mi, mj = ENTITY_LINE.match(lines[i].strip()), ENTITY_LINE.match(lines[j].strip())
    lines[j] = b"#" + mi.group(1) + b"=" + mj.group(2) + b"(" + mj.group(3) + b");"
    return b"\n".join(lines)


def _split_args(text):
    """Top-level comma-separated arguments of a STEP entity (strings and lists kept whole)."""
    args, depth, quote, start = [], 0, False, 0
    for k, ch in enumerate(text):
        c = bytes([ch])
        if c == b"'":
            quote = not quote
        elif not quote and c == b"(":
            depth += 1
        elif not quote and c == b")":
            depth -= 1
        elif not quote and depth == 0 and c == b",":
            args.append(text[start:k])
            start = k + 1
    args.append(text[start:])
    return args


IFC_MUTATIONS = (truncate, flip_bytes, delete_lines, break_reference, wrong_type, duplicate_id)


def xml_mutation(rng, data):
    """Remove or spoil attributes, delete or duplicate elements (the text stays well-formed)."""
    root = etree.fromstring(data)
    elements = [e for e in root.iter() if isinstance(e.tag, str)]
    for _ in range(rng.randint(1, 3)):
        e = rng.choice(elements)
        action = rng.random()
        if e.attrib and action < 0.35:
            del e.attrib[rng.choice(sorted(e.attrib))]
        elif e.attrib and action < 0.8:
            e.set(rng.choice(sorted(e.attrib)), rng.choice(XML_VALUES))
        elif e.getparent() is not None and action < 0.9:
            e.getparent().remove(e)
            elements = [x for x in root.iter() if isinstance(x.tag, str)]
        elif e.getparent() is not None:
            e.addnext(etree.fromstring(etree.tostring(e)))
        elif e.text is not None:
            e.text = rng.choice(XML_VALUES)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8")


XML_MUTATIONS = (xml_mutation, xml_mutation, xml_mutation, truncate, flip_bytes, delete_lines)


# -- the worker: reads case paths on stdin, answers one JSON line each -------------------------------
WORKER = r"""
import json, sys, traceback
from birs_planner import bim
from birs_planner.bim import xml as bxml
from birs_planner.planning.planner import Planner
for line in sys.stdin:
    path = line.strip()
    try:
        building = bim.read(path)
        bxml.to_bytes(building)  # the writer validates the whole model against the XSD
        Planner(building)
        answer = {"outcome": "model", "rooms": len(building.rooms)}
    except bim.BuildingError as exc:
        answer = {"outcome": "error", "message": str(exc)}
    except Exception as exc:
        answer = {"outcome": "traceback", "message": repr(exc), "traceback": traceback.format_exc()}
    print(json.dumps(answer), flush=True)
"""


class Worker:
    def __init__(self):
        self.proc = subprocess.Popen([sys.executable, "-c", WORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, text=True, bufsize=1)

    def run(self, path, timeout):
        """The worker's answer, {"outcome": "crash", ...} when it died, {"outcome": "hang"} after
        ``timeout`` CPU seconds (or WALL_LIMIT_FACTOR times that in wall seconds)."""
        import selectors
        cpu_before = tree_cpu_seconds(self.proc.pid)
        wall_deadline = time.monotonic() + WALL_LIMIT_FACTOR * timeout
        self.proc.stdin.write(path + "\n")
        self.proc.stdin.flush()
        with selectors.DefaultSelector() as sel:
            sel.register(self.proc.stdout, selectors.EVENT_READ)
            while not sel.select(0.5):
                burnt = tree_cpu_seconds(self.proc.pid) - cpu_before
                if burnt > timeout or time.monotonic() > wall_deadline:
                    self.close()
                    return {"outcome": "hang", "message": f"no answer after {burnt:.0f} s of CPU"
                            f" ({WALL_LIMIT_FACTOR * timeout:.0f} s of wall time at most)"}
        line = self.proc.stdout.readline()
        if not line:
            code = self.proc.wait()
            return {"outcome": "crash", "message": f"the reader died (exit status {code})"}
        return json.loads(line)

    def close(self):
        self.proc.kill()
        self.proc.wait()


def sources(include_shared=True):
    """(path, mutations) to fuzz: the bundled IFC, its BIRS XML database, the public IFC models."""
    found = [(SAMPLE_IFC, IFC_MUTATIONS)]
    if include_shared and os.path.isdir(SHARED_IFC):
        found += [(os.path.join(SHARED_IFC, n), IFC_MUTATIONS) for n in sorted(os.listdir(SHARED_IFC))
                  if n.endswith(".ifc")]
    return found


def fuzz(seed, cases=None, seconds=None, case_timeout=CASE_TIMEOUT_S, include_shared=True, log=print,
         verbose=False):
    """Run ``cases`` cases (the same ones for the same seed), or as many as fit in ``seconds``;
    returns {"cases", "outcomes": {outcome: n}, "findings": [...], "work_dir"}."""
    if (cases is None) == (seconds is None):
        raise ValueError("fuzz: give either a number of cases or a number of seconds")
    rng = random.Random(seed)
    work = tempfile.mkdtemp(prefix="birs_fuzz_")
    targets = sources(include_shared)
    originals = {path: open(path, "rb").read() for path, _ in targets}
    worker = Worker()
    # the sample's database, written by the real writer, is the XML seed
    database = os.path.join(work, "sample.birs.xml")
    seed_answer = worker.run(SAMPLE_IFC, 120)
    if seed_answer["outcome"] != "model":
        raise RuntimeError(f"the unmutated sample does not import: {seed_answer}")
    subprocess.run([sys.executable, "-c", f"from birs_planner import bim; bim.save(bim.read({SAMPLE_IFC!r}), "
                    f"{database!r})"], check=True)
    originals[database] = open(database, "rb").read()
    targets.append((database, XML_MUTATIONS))
    outcomes, findings, done = {}, [], 0
    deadline = None if seconds is None else time.monotonic() + seconds

    def more():
        return done < cases if deadline is None else time.monotonic() < deadline
    try:
        while more():
            # the small files most often: a case on a 2-4 MB model costs seconds
            source, mutations = rng.choice(targets[:1] * 3 + [targets[-1]] * 3 + targets[1:-1])
            mutation = rng.choice(mutations)
            data = mutation(rng, originals[source])
            case = os.path.join(work, f"case{done:05d}{os.path.splitext(source)[1]}")
            with open(case, "wb") as f:
                f.write(data)
            started = time.monotonic()
            answer = worker.run(case, case_timeout)
            elapsed = time.monotonic() - started
            done += 1
            outcome = answer["outcome"]
            if outcome == "error" and case not in answer["message"]:
                outcome = "unnamed_error"
            outcomes[outcome] = outcomes.get(outcome, 0) + 1
            if verbose:
                log(f"case {done}: {os.path.basename(source)} {mutation.__name__}: {outcome} ({elapsed:.1f} s) "
                    f"{answer.get('message', '')[:160]}")
            if outcome not in ("model", "error"):
                kept = os.path.join(work, f"finding{len(findings):03d}{os.path.splitext(source)[1]}")
                os.replace(case, kept)
                findings.append({"source": source, "mutation": mutation.__name__, "outcome": outcome, "file": kept,
                                 "message": answer.get("message", ""), "traceback": answer.get("traceback", "")})
                if outcome in ("crash", "hang"):
                    worker = Worker()
            else:
                os.unlink(case)
    finally:
        worker.close()
    return {"cases": done, "outcomes": outcomes, "findings": findings, "work_dir": work}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    how_long = parser.add_mutually_exclusive_group()
    how_long.add_argument("--cases", type=int, help="how many cases (default 40; the same ones for the same seed)")
    how_long.add_argument("--seconds", type=float, help="fuzz for this long instead")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--case-timeout", type=float, default=CASE_TIMEOUT_S,
                        help="a hang after this many CPU seconds (default 20)")
    parser.add_argument("--no-shared", action="store_true", help="only the bundled sample, not ../shared's IFC")
    parser.add_argument("-v", "--verbose", action="store_true", help="one line per case")
    args = parser.parse_args(argv)
    cases = args.cases if args.cases is not None or args.seconds is not None else 40
    result = fuzz(args.seed, cases=cases, seconds=args.seconds, case_timeout=args.case_timeout,
                  include_shared=not args.no_shared, verbose=args.verbose)
    print(f"{result['cases']} cases: " + ", ".join(f"{n} {k}" for k, n in sorted(result["outcomes"].items())))
    for f in result["findings"]:
        print(f"FINDING {f['outcome']}: {f['mutation']} of {f['source']} -> {f['file']}: {f['message']}\n"
              f"{f['traceback']}")
    return 1 if result["findings"] else 0


if __name__ == "__main__":
    sys.exit(main())
