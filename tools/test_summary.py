#!/usr/bin/python3
# The summary tools/test prints after ctest: tests per label (passed, failed, not run), the slowest
# ten, and every failed or not-run test by name. Reads ctest's JUnit file and its test list.
"""Usage: tools/test_summary.py JUNIT.xml BUILD_DIR

JUNIT.xml is what ``ctest --output-junit`` wrote; the labels come from ``ctest --show-only=json-v1``
in BUILD_DIR. Prints only; its exit status is 0 unless the files cannot be read (tools/test keeps
ctest's own status).
"""

import collections
import json
import subprocess
import sys
import xml.etree.ElementTree as ET


def labels_of(build):
    """Test name -> list of labels, from ctest's JSON test list."""
    out = subprocess.run(["ctest", "--test-dir", build, "--show-only=json-v1"], check=True, capture_output=True,
                         text=True).stdout
    labels = {}
    for test in json.loads(out).get("tests", []):
        names = []
        for prop in test.get("properties", []):
            if prop.get("name") == "LABELS":
                names = list(prop.get("value", []))
        labels[test["name"]] = names or ["(none)"]
    return labels


def results_of(junit):
    """(name, status, seconds) per test case: status is passed, failed or not run."""
    results = []
    for case in ET.parse(junit).getroot().iter("testcase"):
        status = case.get("status", "run")
        if status == "run" and case.find("failure") is None:
            state = "passed"
        elif status in ("notrun", "disabled") or case.find("skipped") is not None:
            state = "not run"
        else:
            state = "failed"
        results.append((case.get("name"), state, float(case.get("time", "0") or 0)))
    return results


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    junit, build = argv[1], argv[2]
    try:
        results = results_of(junit)
        labels = labels_of(build)
    except (OSError, ET.ParseError, subprocess.CalledProcessError, json.JSONDecodeError) as e:
        print(f"test summary: cannot read the results ({e})", file=sys.stderr)
        return 1
    counts = collections.defaultdict(collections.Counter)
    for name, state, _ in results:
        for label in labels.get(name, ["(none)"]):
            counts[label][state] += 1
    print("\n== summary")
    print(f"{'label':<12} {'passed':>7} {'failed':>7} {'not run':>8}")
    for label in sorted(counts):
        c = counts[label]
        print(f"{label:<12} {c['passed']:>7} {c['failed']:>7} {c['not run']:>8}")
    total = collections.Counter(state for _, state, _ in results)
    print(f"{'all':<12} {total['passed']:>7} {total['failed']:>7} {total['not run']:>8}")
    print("slowest 10:")
    for name, state, seconds in sorted(results, key=lambda r: -r[2])[:10]:
        print(f"  {seconds:8.1f} s  {name}" + ("" if state == "passed" else f" ({state})"))
    for state in ("failed", "not run"):
        names = [name for name, s, _ in results if s == state]
        print(f"{state}: " + (", ".join(names) if names else "none"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
