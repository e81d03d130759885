#!/usr/bin/env python3
"""Mutation testing for airhybrid (docs/testing.md).

Applies the reviewed mutants of tests/mutation/mutants.txt one at a time to a scratch copy of
the tree, rebuilds incrementally, runs a fast subset of the suite and prints, per mutant,

  KILLED    a test failed (or timed out): the suite notices the bug;
  SURVIVED  every test passed: the bug goes unnoticed;
  STALE     the mutant's search text does not occur exactly once in its file any more (the
            source moved): update the mutant, it is neither killed nor survived;
  INVALID   the mutated tree does not build (a mutant must be a realistic, compiling bug);

then the score KILLED / (KILLED + SURVIVED).  The working tree is never modified: the scratch
copy lives in --work (default: $TMPDIR/airhybrid-mutation), one per parallel job, and is reused
(incremental builds) between runs.

Usage, from the project root:
  tests/mutation/run.sh                 every mutant, one at a time
  tests/mutation/run.sh --only ID[,ID]  the named mutants (also: --only PREFIX*)
  tests/mutation/run.sh --list          the mutants and whether their text matches (no build)
  tests/mutation/run.sh -j N            N mutants at once (N scratch copies)
Needs python3, cmake, ctest and the project's build dependencies; not run in CI.
"""
import argparse
import concurrent.futures
import fnmatch
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

# The fast subset, in stages so that a mutant is caught as cheaply as possible: each C unit
# test of the physics and the accounting is built and run on its own (the ones that catch most
# first), then the program with the Lua tests and the scenario suite.  The first failing stage
# ends the mutant's run.  The slow sandbox, corpus and figure tests are left out.
DEFAULT_STAGES = [([f"test_{n}"], f"^unit_{n}$") for n in
                  ("edges", "energy", "exergy", "cycles", "load", "physics", "sim", "trace")]
DEFAULT_STAGES.append((["airhybrid"], r"^(lua_test_.*|lua_trusted_test_run|scenario_suite)$"))
# the outputs' mutants (src/report: the tables, the figures' data): reached only by a mutant
# that every stage above let pass, so the physics mutants pay nothing for them
DEFAULT_STAGES.append((["test_report"], r"^unit_report$"))
DEFAULT_STAGES.append((["test_report_figures"], r"^unit_report_figures$"))
DEFAULT_STAGES.append((["airhybrid"], r"^command_line$"))
# text, SVG compaction, plotting and the study's load checks: last, for the same reason
DEFAULT_STAGES.append((["test_text"], r"^unit_text$"))
DEFAULT_STAGES.append((["test_svg_compact"], r"^unit_svg_compact$"))
DEFAULT_STAGES.append((["test_plot"], r"^unit_plot$"))
DEFAULT_STAGES.append((["airhybrid"], r"^(sweep|bad_inputs)$"))


class Mutant:
    def __init__(self, mid, line):
        self.id = mid
        self.line = line
        self.file = self.category = self.bug = None
        self.find = self.replace = None

    def check(self):
        for k in ("file", "category", "bug", "find", "replace"):
            if getattr(self, k) is None:
                sys.exit(f"mutants.txt:{self.line}: mutant {self.id} has no '{k}:'")
        if self.find == self.replace:
            sys.exit(f"mutants.txt:{self.line}: mutant {self.id}: find and replace are equal")


def unescape(s):
    return s.replace("\\n", "\n").replace("\\t", "\t")


def parse(path):
    """The list: blocks that start with [id], then 'key: value' lines; '#' starts a comment
    line.  find/replace values are taken verbatim after 'key: ' (\\n and \\t are escapes)."""
    mutants, cur, seen = [], None, set()
    with open(path, encoding="utf-8") as f:
        for n, raw in enumerate(f, 1):
            line = raw.rstrip("\n")
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            if line.startswith("[") and line.rstrip().endswith("]"):
                if cur:
                    cur.check()
                mid = line.strip()[1:-1]
                if mid in seen:
                    sys.exit(f"{path}:{n}: mutant id {mid} appears twice")
                seen.add(mid)
                cur = Mutant(mid, n)
                mutants.append(cur)
                continue
            key, sep, val = line.partition(": ")
            if not sep or cur is None or key not in ("file", "category", "bug", "find",
                                                     "replace"):
                sys.exit(f"{path}:{n}: expected '[id]' or 'file|category|bug|find|replace: "
                         f"value', got: {line}")
            setattr(cur, key, unescape(val) if key in ("find", "replace") else val.strip())
    if cur:
        cur.check()
    return mutants


def occurrences(root, m):
    try:
        with open(os.path.join(root, m.file), encoding="utf-8") as f:
            text = f.read()
    except OSError:
        return None, 0
    return text, text.count(m.find)


def run(cmd, cwd, timeout, log):
    try:
        r = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           timeout=timeout)
        log.append(r.stdout.decode(errors="replace"))
        return r.returncode
    except subprocess.TimeoutExpired as ex:
        log.append((ex.stdout or b"").decode(errors="replace") + "\n[timed out]")
        return None


def sync(src, dst):
    """Copies the tracked tree (src/, lua/, tests/, scenarios/, CMake files) into dst, touching
    only files whose contents differ so that the incremental build stays incremental."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=src,
                           stdout=subprocess.PIPE, check=True).stdout.decode().split("\n")
    for rel in files:
        if not rel or rel.startswith(("build", ".ci/")):
            continue
        s, d = os.path.join(src, rel), os.path.join(dst, rel)
        if not os.path.isfile(s):
            continue
        with open(s, "rb") as f:
            data = f.read()
        try:
            with open(d, "rb") as f:
                if f.read() == data:
                    continue
        except OSError:
            os.makedirs(os.path.dirname(d), exist_ok=True)
        with open(d, "wb") as f:
            f.write(data)
        shutil.copymode(s, d)


class Slot:
    def __init__(self, base, i, args):
        self.dir = os.path.join(base, f"tree{i}")
        self.build = os.path.join(self.dir, "build")
        self.args = args

    def prepare(self):
        os.makedirs(self.dir, exist_ok=True)
        sync(ROOT, self.dir)
        log = []
        rc = run(["cmake", "-S", ".", "-B", "build", "-DCMAKE_BUILD_TYPE=Release",
                  f"-DAH_CYCLES_DIR={self.args.cycles}"], self.dir, 600, log)
        if rc != 0:
            sys.exit("the unmutated tree does not configure:\n" + "".join(log)[-4000:])
        for targets, tests in self.args.stages:
            if self.make(targets, log) != 0:
                sys.exit("the unmutated tree does not build:\n" + "".join(log)[-4000:])
            if self.test(tests, log) != 0:
                sys.exit("the unmutated tree fails the chosen tests:\n" + "".join(log)[-4000:])

    def make(self, targets, log):
        cmd = ["cmake", "--build", "build", "-j", str(self.args.build_jobs)]
        for t in targets:
            cmd += ["--target", t]
        return run(cmd, self.dir, 900, log)

    def test(self, tests, log):
        return run(["ctest", "--test-dir", "build", "-R", tests, "-j", "1",
                    "--timeout", str(self.args.timeout), "--stop-on-failure"],
                   self.dir, self.args.timeout * 4, log)

    def mutate(self, m):
        path = os.path.join(self.dir, m.file)
        text, n = occurrences(self.dir, m)
        if n != 1:
            return "STALE", f"search text occurs {n} times in {m.file}"
        with open(path, "w", encoding="utf-8") as f:
            f.write(text.replace(m.find, m.replace, 1))
        log = []
        t0 = time.time()
        try:
            for targets, tests in self.args.stages:
                if self.make(targets, log) != 0:
                    return "INVALID", "does not build"
                rc = self.test(tests, log)
                if rc is None:
                    return "KILLED", "timed out"
                if rc != 0:
                    out = "".join(log)
                    failed = re.findall(r"Test +#\d+: (\S+) \.*\s*\*\*\*", out)
                    return "KILLED", "by " + (", ".join(failed[:3]) or "a failing test")
            return "SURVIVED", ""
        finally:
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
            self.elapsed = time.time() - t0


def main():
    ap = argparse.ArgumentParser(description="airhybrid mutation testing (docs/testing.md)")
    ap.add_argument("--only", help="comma-separated mutant ids (glob patterns allowed)")
    ap.add_argument("--list", action="store_true", help="list the mutants; no build")
    ap.add_argument("-j", type=int, default=1, help="mutants at once (scratch copies)")
    ap.add_argument("--build-jobs", type=int, default=1, help="compiler jobs per build")
    ap.add_argument("--timeout", type=int, default=60, help="seconds per test")
    ap.add_argument("--tests", help="ctest -R regex of the subset (default: stages, "
                    "each C unit test of the physics, then the Lua tests and the scenario suite)")
    ap.add_argument("--targets", help="comma-separated build targets for --tests "
                    "(default: airhybrid and every test_* executable)")
    ap.add_argument("--mutants", default=os.path.join(HERE, "mutants.txt"))
    ap.add_argument("--work", default=os.path.join(tempfile.gettempdir(),
                                                   "airhybrid-mutation"))
    ap.add_argument("--cycles", default=os.environ.get(
        "AH_CYCLES_DIR", os.path.normpath(os.path.join(ROOT, "..", "shared", "cycles"))),
        help="the reference driving cycles (default: ../shared/cycles)")
    args = ap.parse_args()

    mutants = parse(args.mutants)
    if args.only:
        pats = args.only.split(",")
        mutants = [m for m in mutants if any(fnmatch.fnmatchcase(m.id, p) for p in pats)]
        if not mutants:
            sys.exit(f"no mutant matches --only {args.only}")

    if args.list:
        stale = 0
        for m in mutants:
            _, n = occurrences(ROOT, m)
            state = "ok" if n == 1 else f"STALE ({n} matches)"
            stale += n != 1
            print(f"{m.id:28} {m.category:12} {m.file:40} {state}")
        print(f"{len(mutants)} mutants, {stale} stale")
        return 0

    if not os.path.isdir(args.cycles):
        print(f"note: no reference cycles at {args.cycles}; the tests that need them skip",
              file=sys.stderr)
    args.cycles = os.path.abspath(args.cycles)
    # keep only the targets this tree defines (the unit tests that exist)
    unit = os.path.join(ROOT, "tests", "unit")

    def exists(t):
        return not t.startswith("test_") or os.path.exists(os.path.join(unit, t + ".c"))
    if args.tests:
        targets = args.targets.split(",") if args.targets else (
            ["airhybrid"] + [t for st in DEFAULT_STAGES for t in st[0] if t != "airhybrid"])
        args.stages = [([t for t in targets if t and exists(t)], args.tests)]
    else:
        args.stages = [(ts, rx) for ts, rx in DEFAULT_STAGES if all(exists(t) for t in ts)]

    nslots = max(1, min(args.j, len(mutants)))
    slots = [Slot(args.work, i, args) for i in range(nslots)]
    print(f"preparing {nslots} scratch build(s) in {args.work} ...", flush=True)
    for s in slots:
        s.prepare()

    free = list(slots)
    results = {}
    t_start = time.time()

    def job(m):
        s = free.pop()
        try:
            r = s.mutate(m)
            return m, r, s.elapsed
        finally:
            free.append(s)

    with concurrent.futures.ThreadPoolExecutor(nslots) as pool:
        for m, (state, why), dt in pool.map(job, mutants):
            results[m.id] = state
            print(f"{state:8} {m.id:28} {dt:5.1f} s  {m.file}: {m.bug}"
                  + (f"  [{why}]" if why and state != "SURVIVED" else ""), flush=True)

    k = sum(1 for v in results.values() if v == "KILLED")
    s = sum(1 for v in results.values() if v == "SURVIVED")
    st = sum(1 for v in results.values() if v == "STALE")
    inv = sum(1 for v in results.values() if v == "INVALID")
    score = 100.0 * k / (k + s) if k + s else float("nan")
    print(f"\n{len(results)} mutants: {k} killed, {s} survived, {st} stale, {inv} invalid; "
          f"score {score:.1f} % ({k}/{k + s}) in {time.time() - t_start:.0f} s")
    if s:
        print("survivors: " + ", ".join(m for m, v in results.items() if v == "SURVIVED"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
