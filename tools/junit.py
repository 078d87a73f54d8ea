#!/usr/bin/env python3
"""Tiny JUnit helper for tools/run_tests.sh.

  junit.py lint SUITE RC LOG OUT.xml   record a lint run as one test case
  junit.py summary DIR                 count test cases in DIR's XML; print 'N passed, N failed'
"""
import glob
import os
import sys
import xml.etree.ElementTree as ET
from xml.sax.saxutils import escape


def lint(suite, rc, log, out):
    text = open(log, encoding="utf-8", errors="replace").read()
    ok = rc == "0"
    body = "" if ok else f'<failure message="{suite} found problems">{escape(text[-20000:])}</failure>'
    with open(out, "w") as f:
        f.write(f'<testsuite name="{suite}" tests="1" failures="{0 if ok else 1}" errors="0">'
                f'<testcase classname="lint" name="{suite}">{body}</testcase></testsuite>\n')
    print(f"{suite}: {'clean' if ok else 'FAILED'}")
    if not ok:
        print(text[-4000:])


def summary(directory):
    passed = failed = skipped = 0
    bad = []
    for path in sorted(glob.glob(os.path.join(directory, "**", "*.xml"), recursive=True)):
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError:
            failed += 1
            bad.append(f"{path} (unreadable)")
            continue
        for case in root.iter("testcase"):
            if case.find("skipped") is not None:
                skipped += 1
            elif case.find("failure") is not None or case.find("error") is not None:
                failed += 1
                bad.append(f"{os.path.relpath(path, directory)}: {case.get('classname')}.{case.get('name')}")
            else:
                passed += 1
    for b in bad:
        print("FAILED:", b)
    if passed + failed == 0:
        failed, bad = 1, ["no tests ran"]
        print("FAILED: no tests ran")
    print(f"{passed} passed, {failed} failed, {skipped} skipped")
    return 1 if failed else 0


if __name__ == "__main__":
    if sys.argv[1] == "lint":
        lint(*sys.argv[2:6])
    else:
        sys.exit(summary(sys.argv[2]))
