#!/usr/bin/env python3
"""The resolved options in RUN/run.log hold -NAME VALUE for each NAME=VALUE given (what the run
used: e.g. the coupled runs' step control, README "The retention curve between steps").
Usage: check_resolved.py RUN NAME=VALUE [...]"""
import os
import sys


def main(argv):
    run, pairs = argv[1], [a.split("=", 1) for a in argv[2:]]
    with open(os.path.join(run, "run.log")) as f:
        lines = {l.strip() for l in f}
    bad = ["-%s %s" % (n, v) for n, v in pairs if "-%s %s" % (n, v) not in lines]
    for b in bad:
        print("FAIL: run.log does not resolve %s" % b)
    print("%d of %d resolved as expected" % (len(pairs) - len(bad), len(pairs)))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
