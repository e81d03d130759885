#!/usr/bin/env python3
"""Compares the run summaries of two snapshots of the shipped scenarios (a speed change must
not change the results).

Usage: compare_results.py BASE NEW [--tol 1e-12]

BASE and NEW are two JSON files of `airhybrid run FILE --json`, or two directories of them
(compared by file name).  Only the fields present in BASE are compared, so fields added since
then do not count.  For each scenario summary:
  - a field in joules (name ending in _J) may differ by at most tol x fuel_energy_J of BASE;
  - any other number by at most tol relative to its own size (an integer or a boolean not at
    all);
  - strings and booleans must be equal; a null must stay null.
Prints one line per file (bit-identical, within tolerance with the largest difference, or the
fields that differ) and exits 1 when any field is outside the tolerance or missing.  A file
that is not JSON in BASE (a scenario that fails on purpose) must have the same text in NEW.
"""
import json
import math
import os
import sys


def summaries(doc):
    """The scenario summaries of one `run --json` output: one object or a list of them."""
    if isinstance(doc, dict) and isinstance(doc.get("scenarios"), list):
        return [s for s in doc["scenarios"] if isinstance(s, dict)]
    return [doc] if isinstance(doc, dict) else []


def walk(base, new, path, scale, tol, out):
    """Appends (path, base, new, size of the difference in its unit) for every difference."""
    if isinstance(base, dict):
        if not isinstance(new, dict):
            out.append((path, base, new, math.inf))
            return
        for k, v in base.items():
            if k not in new:
                out.append((path + k, v, "<missing>", math.inf))
            else:
                walk(v, new[k], path + k + ".", scale, tol, out)
        return
    if isinstance(base, list):
        if not isinstance(new, list) or len(new) != len(base):
            out.append((path, base, new, math.inf))
            return
        for i, (a, b) in enumerate(zip(base, new)):
            walk(a, b, "%s%d." % (path, i), scale, tol, out)
        return
    name = path.rstrip(".")
    if isinstance(base, bool) or isinstance(base, str) or base is None:
        if base != new:
            out.append((name, base, new, math.inf))
        return
    if not isinstance(new, (int, float)) or isinstance(new, bool):
        out.append((name, base, new, math.inf))
        return
    if base == new:
        return
    if isinstance(base, int) and isinstance(new, int):
        out.append((name, base, new, math.inf))
        return
    d = abs(new - base)
    leaf = name.split(".")[-1]
    # energies against the fuel energy; everything else against itself
    ref = scale if leaf.endswith("_J") else abs(base)
    rel = d / ref if ref > 0 else math.inf
    out.append((name, base, new, rel))


def compare_docs(base, new, tol):
    """Returns (bad, worst, count): the differences beyond tol, the largest within, how many."""
    bs, ns = summaries(base), summaries(new)
    bad, worst, count = [], 0.0, 0
    if len(bs) != len(ns):
        return [("scenarios", len(bs), len(ns), math.inf)], 0.0, 1
    for b, n in zip(bs, ns):
        scale = abs(b.get("fuel_energy_J") or 0.0)
        diffs = []
        walk(b, n, (b.get("scenario", "?") + ": ") if len(bs) > 1 else "", scale, tol, diffs)
        for d in diffs:
            count += 1
            if d[3] > tol:
                bad.append(d)
            else:
                worst = max(worst, d[3])
    return bad, worst, count


def load(path):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    try:
        return json.loads(text), text
    except ValueError:
        return None, text


def compare_file(bpath, npath, tol):
    b, btext = load(bpath)
    if not os.path.exists(npath):
        return False, "missing in the new snapshot"
    n, ntext = load(npath)
    if b is None:
        return (btext == ntext), ("same text (not JSON)" if btext == ntext else
                                  "text differs (not JSON)")
    if n is None:
        return False, "not JSON in the new snapshot"
    bad, worst, count = compare_docs(b, n, tol)
    if bad:
        lines = ["%d field(s) outside %.0e:" % (len(bad), tol)]
        for name, x, y, rel in bad[:20]:
            lines.append("    %s: %r -> %r (%.3g)" % (name, x, y, rel))
        return False, "\n".join(lines)
    if count == 0:
        return True, "bit-identical"
    return True, "%d field(s) differ, largest %.3g (within %.0e)" % (count, worst, tol)


def main(argv):
    args = [a for a in argv[1:] if not a.startswith("--")]
    tol = 1e-12
    if "--tol" in argv:
        tol = float(argv[argv.index("--tol") + 1])
        args = [a for a in args if a != argv[argv.index("--tol") + 1]]
    if len(args) != 2:
        sys.stderr.write(__doc__)
        return 2
    base, new = args
    if os.path.isdir(base):
        names = sorted(f for f in os.listdir(base) if f.endswith(".json"))
        pairs = [(os.path.join(base, f), os.path.join(new, f), f) for f in names]
    else:
        pairs = [(base, new, os.path.basename(base))]
    ok_all = True
    for bp, np_, name in pairs:
        ok, msg = compare_file(bp, np_, tol)
        ok_all = ok_all and ok
        print("%-36s %s %s" % (name, "ok  " if ok else "FAIL", msg))
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
