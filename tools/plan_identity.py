#!/usr/bin/env python3
"""Show that a change of the code leaves every plan file the same, byte for byte.

`write` compiles, with the `plancc` that Python imports (set PYTHONPATH to
another checkout's `compiler/` to use that one), every plan the project
makes for the parts in parts/:

- for each model (thesis, robust, calibrated), with and without
  --modulo-symmetry: the `--all-goals --json` report, and the plan file of
  every reachable goal;
- the calibrated model with a small calibration (`--calib-trials 3
  --calib-coarse 8 --calib-step 4`, built into OUT/cache) for every part,
  and with the default calibration from the cache given with
  --default-cache for the parts named with --default-parts (an
  `--all-goals` compile fills the cache; without a table there, it builds one);

and writes OUT/MANIFEST (sha256 and path of each file). `compare A B` reads
two such manifests and prints each file that differs or is missing, then
one summary line; its exit code is 0 only when every file is identical.

    PYTHONPATH=../old/compiler .venv/bin/python tools/plan_identity.py write /tmp/before
    .venv/bin/python tools/plan_identity.py write /tmp/after
    .venv/bin/python tools/plan_identity.py compare /tmp/before /tmp/after
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MODELS = ("thesis", "robust", "calibrated")
QUICK = ["--calib-trials", "3", "--calib-coarse", "8", "--calib-step", "4"]


def _plancc(argv: list[str]) -> tuple[int, str]:
    from plancc.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = main(argv)
    return rc, out.getvalue()


def _variants(part: Path, default_cache: str | None):
    """(name, extra options, cache dir or None) of each run of one part."""
    for model in MODELS:
        for sym in (False, True):
            extra = ["--model", model] + (["--modulo-symmetry"] if sym else [])
            tag = model + ("-sym" if sym else "")
            if model != "calibrated":
                yield tag, extra, None
                continue
            yield tag + "-quick", extra + QUICK, "quick"
            if default_cache:
                yield tag + "-default", extra, default_cache


def write(out: Path, parts: list[Path], default_cache: str | None, default_parts: list[str]) -> int:
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for part in parts:
        for tag, extra, cache in _variants(part, default_cache if part.stem in default_parts else None):
            if cache == "quick":
                os.environ["PLANCC_CACHE_DIR"] = str(out / "cache")
            elif cache:
                os.environ["PLANCC_CACHE_DIR"] = cache
            d = out / part.stem / tag
            d.mkdir(parents=True, exist_ok=True)
            rc, text = _plancc(["compile", str(part), "--all-goals", "--json", *extra])
            if rc != 0:
                print(f"plan_identity: {part.name} {tag}: plancc exited {rc}", file=sys.stderr)
                return 1
            doc = json.loads(text)
            for key in ("calibration_file",):   # a path, not a plan
                for g in doc["goals"]:
                    g.pop(key, None)
            (d / "all-goals.json").write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
            files.append(d / "all-goals.json")
            for g in doc["goals"]:
                if not g["reachable"]:
                    continue
                goal = f"{g['goal']['name']}:{g['goal']['palm']}"
                f = d / f"{g['goal']['name']}-{g['goal']['palm']}.bin"
                # the plan itself: certification (a calibrated plan's default) writes it or not
                rc, _ = _plancc(["compile", str(part), "--goal", goal, "-o", str(f), "--uncertified", *extra])
                if rc != 0:
                    print(f"plan_identity: {part.name} {tag} {goal}: plancc exited {rc}", file=sys.stderr)
                    return 1
                files.append(f)
            print(f"plan_identity: {part.stem} {tag}: {doc['reachable']} of {doc['total']} goals",
                  file=sys.stderr)
    lines = [f"{hashlib.sha256(f.read_bytes()).hexdigest()}  {f.relative_to(out)}" for f in files]
    (out / "MANIFEST").write_text("\n".join(sorted(lines, key=lambda s: s[66:])) + "\n")
    print(f"plan_identity: {len(files)} files in {out / 'MANIFEST'}")
    return 0


def _manifest(d: Path) -> dict[str, str]:
    rows = {}
    for line in (d / "MANIFEST").read_text().splitlines():
        digest, path = line.split("  ", 1)
        rows[path] = digest
    return rows


def compare(a: Path, b: Path) -> int:
    ma, mb = _manifest(a), _manifest(b)
    bad = 0
    for path in sorted(set(ma) | set(mb)):
        if path not in mb:
            print(f"only in {a}: {path}")
        elif path not in ma:
            print(f"only in {b}: {path}")
        elif ma[path] != mb[path]:
            print(f"differs: {path}")
        else:
            continue
        bad += 1
    same = len(set(ma) & set(mb)) - sum(ma[p] != mb[p] for p in set(ma) & set(mb))
    bins = sum(p.endswith(".bin") for p in ma if p in mb and ma[p] == mb[p])
    print(f"plan_identity: {same} files identical ({bins} plan files, {same - bins} reports), {bad} not")
    return 0 if bad == 0 and ma else 1


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write", help="compile every plan into OUT and write OUT/MANIFEST")
    w.add_argument("out", type=Path)
    w.add_argument("--parts", nargs="*", type=Path, default=None, help="default: every part in parts/")
    w.add_argument("--default-cache", default=None, metavar="DIR",
                   help="a calibration cache holding the default tables of --default-parts")
    w.add_argument("--default-parts", nargs="*", default=[], metavar="NAME",
                   help="parts (file names without .json) also compiled with the default calibration")
    c = sub.add_parser("compare", help="compare two OUT folders' manifests")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    args = p.parse_args(argv)
    if args.cmd == "compare":
        return compare(args.a, args.b)
    parts = args.parts or sorted((ROOT / "parts").glob("*.json"))
    return write(args.out, [p.resolve() for p in parts], args.default_cache, args.default_parts)


if __name__ == "__main__":
    raise SystemExit(main())
