#!/usr/bin/env python3
"""Table-driven bad-input test (issue: reliability).

Every case in tests/reliability/cases/*.py (a list CASES of dicts) runs the wetpack executable
in a fresh working directory that already holds files (a note, a previous wetpack output
directory), and asserts:
  - the exit status (2 unless the case says otherwise);
  - exactly one line on stdout+stderr starts with "wetpack:" and it matches the case's pattern;
  - no traceback (PETSc error stack, HDF5 error stack, Python traceback, MPI_ABORT banner,
    segmentation fault);
  - no new file or directory in the working directory (the packing cache lives outside it)
    and every pre-existing file unchanged (SHA-256 before and after).

A case is a dict:
  name     unique name
  args     wetpack arguments; "{small}" as one item expands to the small cached sample's
           arguments (500 grains, -packing_cache_dir, -quiet, -output_dir {tmp}/out);
           "{tmp}" (the working directory), "{data}" (tests/reliability/data), "{src}" (the
           source tree), "{cache}" (the packing cache) are substituted inside items
  pattern  regular expression the one wetpack: line must match (re.search)
  rc       expected exit status (default 2)
  setup    optional callable(tmp) creating more files before the checksums are taken
  ranks    optional: run under mpirun -n RANKS --quiet
  allow_new  optional list of glob patterns (relative to tmp) that may appear
  check    optional callable(tmp, output) -> error string or None, extra assertion

Usage: bad_input_table.py WETPACK CACHE_DIR [MPIEXEC] [-g GROUP] [-k SUBSTRING] [-j N]
(GROUP: one cases file, e.g. options; ctest runs one case per group.)
Prints "N passed, M failed" and exits non-zero on any failure.
"""
import concurrent.futures
import fnmatch
import hashlib
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.dirname(os.path.dirname(HERE))
TRACEBACK = re.compile(r"PETSC ERROR|HDF5-DIAG|Traceback \(most recent|MPI_ABORT|Segmentation fault|"
                       r"terminate called|std::bad_alloc|core dumped|^\s*#\d+ ", re.M)


def load_cases():
    cases = []
    folder = os.path.join(HERE, "cases")
    for fname in sorted(os.listdir(folder)):
        if not fname.endswith(".py") or fname.startswith("_"):
            continue
        spec = importlib.util.spec_from_file_location("cases_" + fname[:-3], os.path.join(folder, fname))
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        for c in mod.CASES:
            c = dict(c)
            c["group"] = fname[:-3]
            cases.append(c)
    names = [c["name"] for c in cases]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise SystemExit("duplicate case names: " + ", ".join(sorted(dup)))
    return cases


def tree_state(root):
    """{relative path: sha256 or 'dir' or 'link'} of everything under root."""
    state = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for d in dirnames:
            p = os.path.join(dirpath, d)
            state[os.path.relpath(p, root)] = "link" if os.path.islink(p) else "dir"
        for f in filenames:
            p = os.path.join(dirpath, f)
            rel = os.path.relpath(p, root)
            if os.path.islink(p):
                state[rel] = "link:" + os.readlink(p)
            else:
                with open(p, "rb") as fh:
                    state[rel] = hashlib.sha256(fh.read()).hexdigest()
    return state


def populate(tmp):
    """Files a user already has: a note, and a previous wetpack output directory."""
    with open(os.path.join(tmp, "notes.txt"), "w") as f:
        f.write("my notes, not wetpack's\n")
    prev = os.path.join(tmp, "prev")
    os.makedirs(os.path.join(prev, "snapshots"))
    with open(os.path.join(prev, "retention.csv"), "w") as f:
        f.write("time,Sr\n0,0.5\n")
    with open(os.path.join(prev, "run.log"), "w") as f:
        f.write("# wetpack output directory\n")


def expand(args, tmp, cache):
    small = ["-packing_n", "500", "-packing_aspect", "1,1,2.5", "-packing_cache_dir", cache,
             "-quiet", "-output_plots", "0", "-output_dir", os.path.join(tmp, "out")]
    out = []
    for a in args:
        if a == "{small}":
            out += small
        else:
            out.append(a.replace("{tmp}", tmp).replace("{data}", os.path.join(HERE, "data"))
                        .replace("{src}", SRC).replace("{cache}", cache))
    return out


def run_case(case, wetpack, cache, mpiexec):
    tmp = tempfile.mkdtemp(prefix="wp_bad_")
    try:
        populate(tmp)
        if case.get("setup"):
            case["setup"](tmp)
        before = tree_state(tmp)
        cmd = [wetpack] + expand(case["args"], tmp, cache)
        if case.get("ranks"):
            cmd = [mpiexec, "--quiet", "--oversubscribe", "-n", str(case["ranks"])] + cmd
        env = dict(os.environ)
        env.update(case.get("env", {}))
        try:
            p = subprocess.run(cmd, cwd=tmp, env=env, stdin=subprocess.DEVNULL,
                               capture_output=True, text=True, timeout=case.get("timeout", 60))
            output, rc = p.stdout + p.stderr, p.returncode
        except subprocess.TimeoutExpired as e:
            return ["timed out: " + " ".join(cmd)], ""
        errors = []
        want_rc = case.get("rc", 2)
        if rc != want_rc:
            errors.append("exit status %d, expected %d" % (rc, want_rc))
        lines = [l for l in output.splitlines() if l.startswith("wetpack:")]
        if len(lines) != 1:
            errors.append("%d lines start with 'wetpack:' (expected one)" % len(lines))
        if not any(re.search(case["pattern"], l) for l in lines):
            errors.append("no wetpack: line matches %r" % case["pattern"])
        if TRACEBACK.search(output):
            errors.append("output shows a traceback")
        after = tree_state(tmp)
        allow = case.get("allow_new", [])
        for rel in sorted(set(after) - set(before)):
            if not any(fnmatch.fnmatch(rel, g) for g in allow):
                errors.append("new file " + rel)
        for rel in sorted(set(before)):
            if rel not in after:
                errors.append("removed " + rel)
            elif after[rel] != before[rel]:
                errors.append("changed " + rel)
        if case.get("check"):
            msg = case["check"](tmp, output)
            if msg:
                errors.append(msg)
        return errors, output
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main():
    argv = sys.argv[1:]
    sub, jobs, group = None, 2, None
    if "-g" in argv:
        i = argv.index("-g")
        group = argv[i + 1]
        del argv[i:i + 2]
    if "-k" in argv:
        i = argv.index("-k")
        sub = argv[i + 1]
        del argv[i:i + 2]
    if "-j" in argv:
        i = argv.index("-j")
        jobs = int(argv[i + 1])
        del argv[i:i + 2]
    wetpack, cache = os.path.abspath(argv[0]), os.path.abspath(argv[1])
    mpiexec = argv[2] if len(argv) > 2 else "mpiexec"
    cases = [c for c in load_cases() if (sub is None or sub in c["name"]) and (group is None or c["group"] == group)]
    if not cases:
        raise SystemExit("no case matches")
    passed = failed = 0
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(run_case, c, wetpack, cache, mpiexec): c for c in cases}
        for fut in concurrent.futures.as_completed(futures):
            c = futures[fut]
            errors, output = fut.result()
            if errors:
                failed += 1
                print("FAIL %s/%s: %s" % (c["group"], c["name"], "; ".join(errors)))
                print("  args: " + " ".join(c["args"]))
                for l in output.splitlines()[:12]:
                    print("  | " + l)
            else:
                passed += 1
                print("ok   %s/%s" % (c["group"], c["name"]))
    print("%d passed, %d failed" % (passed, failed))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
