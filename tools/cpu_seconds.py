#!/usr/bin/python3
# User + system CPU seconds of a command's whole process tree, the minimum of N runs; as a child
# subreaper, so that helpers which outlive the command (Open MPI's singleton orted) are counted too.
"""Usage: cpu_seconds.py [--repeats N] COMMAND ...   prints 'own S tree S' (minimum over runs)."""
import ctypes
import os
import subprocess
import sys


def main(argv):
    repeats = 3
    if argv[:1] == ["--repeats"]:
        repeats, argv = int(argv[1]), argv[2:]
    if not argv:
        print(__doc__, file=sys.stderr)
        return 2
    ctypes.CDLL(None).prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER
    best = None
    for _ in range(repeats):
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _, _, usage = os.wait4(proc.pid, 0)
        own = tree = usage.ru_utime + usage.ru_stime
        while True:
            try:
                _, _, orphan = os.wait4(-1, 0)
            except ChildProcessError:
                break
            tree += orphan.ru_utime + orphan.ru_stime
        best = (own, tree) if best is None or tree < best[1] else best
    print(f"own {best[0]:.4f} tree {best[1]:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
