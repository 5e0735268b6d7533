"""Long fuzz run of tests/test_fuzz.py's strategies (issue 8; not run in CI).

Runs every fuzz test of tests/test_fuzz.py with fresh random examples
(hypothesis, not derandomized) in rounds until the time budget is used,
counts generated cases and crashes (any exception that is not a
LexfilterError), and prints one summary line per test plus a total.

    python3 benchmarks/fuzz_long.py --minutes 15 [--examples 500] [--json out.json]

Exit code 1 if anything crashed (the failing example is printed by
hypothesis).
"""

import argparse
import json
import os
import sys
import tempfile
import time
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path[:0] = [ROOT, os.path.join(ROOT, "tests")]


class _TmpFactory:
    """Stand-in for pytest's tmp_path_factory."""

    def __init__(self):
        self.base = tempfile.mkdtemp(prefix="lexfilter-fuzz-")
        self.i = 0

    def mktemp(self, name):
        import pathlib
        self.i += 1
        p = pathlib.Path(self.base) / f"{name}{self.i}"
        p.mkdir()
        return p


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--examples", type=int, default=500, help="examples per test per round")
    ap.add_argument("--json", help="write the counts here")
    a = ap.parse_args(argv)

    os.environ["LEXFILTER_FUZZ_EXAMPLES"] = str(a.examples)
    import test_fuzz

    tests = {k: getattr(test_fuzz, k) for k in dir(test_fuzz) if k.startswith("test_fuzz_")}
    counts = {k: 0 for k in tests}
    crashes = {k: [] for k in tests}
    for name, test in tests.items():  # count examples (hypothesis lets us wrap inner_test)
        inner = test.hypothesis.inner_test

        def counted(*args, _inner=inner, _name=name, **kw):
            counts[_name] += 1
            return _inner(*args, **kw)

        test.hypothesis.inner_test = counted
    factory = _TmpFactory()
    deadline = time.monotonic() + 60 * a.minutes
    rounds = 0
    while time.monotonic() < deadline:
        rounds += 1
        for name, test in tests.items():
            if time.monotonic() >= deadline:
                break
            try:
                if name in ("test_fuzz_loaders", "test_fuzz_pickpoints_points"):
                    test(tmp_path_factory=factory)
                else:
                    test()
            except Exception:  # noqa: BLE001 - a crash: record and go on
                crashes[name].append(traceback.format_exc())
                print(f"CRASH in {name}:\n{crashes[name][-1]}", file=sys.stderr)
    total = sum(counts.values())
    n_crash = sum(len(v) for v in crashes.values())
    for k in sorted(tests):
        print(f"{k:55s} {counts[k]:8d} cases {len(crashes[k]):3d} crashes")
    print(f"TOTAL {total} generated cases in {rounds} round(s), {n_crash} crashes, "
          f"{a.minutes:g} min budget")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(dict(cases=counts, crashes={k: len(v) for k, v in crashes.items()},
                           total=total, total_crashes=n_crash, minutes=a.minutes), fh, indent=1)
    return 1 if n_crash else 0


if __name__ == "__main__":
    sys.exit(main())
