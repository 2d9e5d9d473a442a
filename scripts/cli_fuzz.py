#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""Process-level fuzz of the command line (issue 10): mutated copies of a small recording through
`vsfix validate`, `vsfix info` and `vsfix replay`, each case in its own process with a time limit.

Every case must end with exit 0 (the mutation left a readable dataset) or exit 2 with the error as
one line `vsfix: ...` on stderr (validate: exit 1 with its problem lines on stdout). A signal (crash), a time-out
(hang), exit 1 (`internal error`, a bug) or any other exit is a finding: the case's folder is kept
under --keep and the run fails. Prints the reliability table (one row per mutation class) and writes
it as JSON.

  scripts/cli_fuzz.py --vsfix build/apps/vsfix --dataset REC --cases 2000 [--seed 1] [--jobs 2]
                      [--json F] [--keep DIR]
"""

import argparse
import concurrent.futures
import json
import os
import random
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

TABLES = ["frames.csv", "robot.csv", "ground_truth.csv", "keypoints.csv"]
COMMANDS = ["validate", "info", "replay"]
# Values that have broken readers elsewhere: non-finite, huge, tiny, negative, wrong type, empty.
BAD_NUMBERS = ["nan", "-nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "-1", "0", "-0",
               "18446744073709551616", "9223372036854775807", "-9223372036854775809", "1e19",
               "0x10", "1,5", "", " ", "abc", "\"\"", "[]", "{}", "~", "true", "3.4.5"]
BAD_YAML = ["&a [*a]", "*nope", "[" * 200 + "]" * 200, "{a: 1, a: 2}", "!!binary AAAA",
            "\"" + "x" * 70000 + "\"", "? [1]\n: 2", "[1, 2, 3]", "{}", "null", "'unterminated",
            "&x {k: &y [*x, *y]}", "- - - - - - - - - - -"]


def read(path):
    with open(path, "rb") as f:
        return f.read()


def write(path, data):
    if os.path.islink(path) or os.path.exists(path):
        os.unlink(path)  # the copy hard-links the pristine files: never write through a link
    with open(path, "wb") as f:
        f.write(data)


def png_chunk(kind, payload):
    return (struct.pack(">I", len(payload)) + kind + payload +
            struct.pack(">I", zlib.crc32(kind + payload) & 0xFFFFFFFF))


def files_of(root):
    out = []
    for base, _, names in os.walk(root):
        for n in names:
            out.append(os.path.relpath(os.path.join(base, n), root))
    return sorted(out)


def mutate_bytes(rng, folder, files):
    """Random byte flips, inserts and deletes in one file."""
    rel = rng.choice(files)
    data = bytearray(read(os.path.join(folder, rel)))
    for _ in range(rng.randint(1, 8)):
        op = rng.randrange(3)
        at = rng.randrange(len(data) + 1)
        if op == 0 and data:
            data[min(at, len(data) - 1)] ^= 1 << rng.randrange(8)
        elif op == 1:
            data[at:at] = bytes([rng.randrange(256)])
        elif data:
            del data[min(at, len(data) - 1)]
    write(os.path.join(folder, rel), bytes(data))
    return rel


def mutate_truncate(rng, folder, files):
    """A file cut short at a random offset (a killed writer, a full disk)."""
    rel = rng.choice(files)
    data = read(os.path.join(folder, rel))
    write(os.path.join(folder, rel), data[:rng.randrange(len(data) + 1)])
    return rel


def mutate_lines(rng, folder, _files):
    """CSV rows deleted, duplicated, swapped or appended half-written."""
    rel = rng.choice(TABLES)
    lines = read(os.path.join(folder, rel)).split(b"\n")
    for _ in range(rng.randint(1, 4)):
        if len(lines) < 2:
            break
        i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
        op = rng.randrange(4)
        if op == 0:
            del lines[i]
        elif op == 1:
            lines.insert(i, lines[j])
        elif op == 2:
            lines[i], lines[j] = lines[j], lines[i]
        else:
            lines.append(lines[j][:rng.randrange(len(lines[j]) + 1)])
    write(os.path.join(folder, rel), b"\n".join(lines))
    return rel


def mutate_field(rng, folder, _files):
    """One CSV field replaced by a non-finite, out-of-range or mistyped value."""
    rel = rng.choice(TABLES)
    lines = read(os.path.join(folder, rel)).decode("utf-8", "replace").split("\n")
    rows = [i for i, line in enumerate(lines) if line and i > 0]
    if not rows:
        return rel
    i = rng.choice(rows)
    fields = lines[i].split(",")
    fields[rng.randrange(len(fields))] = rng.choice(BAD_NUMBERS)
    lines[i] = ",".join(fields)
    write(os.path.join(folder, rel), "\n".join(lines).encode())
    return rel


def mutate_yaml(rng, folder, _files):
    """One value of dataset.yaml replaced by a bad number or hostile YAML, or a key duplicated."""
    path = os.path.join(folder, "dataset.yaml")
    lines = read(path).decode("utf-8", "replace").split("\n")
    values = [i for i, line in enumerate(lines) if ":" in line and not line.lstrip().startswith("#")]
    i = rng.choice(values)
    key, _, _ = lines[i].partition(":")
    if rng.random() < 0.2:
        lines.insert(i, lines[i])  # a duplicate key
    else:
        lines[i] = key + ": " + rng.choice(BAD_NUMBERS + BAD_YAML)
    write(path, "\n".join(lines).encode())
    return "dataset.yaml"


def mutate_filesystem(rng, folder, files):
    """A file removed, emptied, made a folder, a symlink loop or a link to /dev/zero."""
    rel = rng.choice(files + ["images", "images/left"])
    path = os.path.join(folder, rel)
    op = rng.randrange(5)
    if os.path.isdir(path) and not os.path.islink(path):
        shutil.rmtree(path)
    elif os.path.lexists(path):
        os.unlink(path)
    if op == 1:
        write(path, b"")
    elif op == 2:
        os.makedirs(path)
    elif op == 3:
        os.symlink(os.path.basename(path), path)  # points at itself
    elif op == 4:
        os.symlink("/dev/zero", path)
    return rel


def mutate_image(rng, folder, files):
    """An image replaced: random bytes, another size declared, a huge PNG header, other depth."""
    images = [f for f in files if f.startswith("images/")]
    rel = rng.choice(images)
    path = os.path.join(folder, rel)
    data = read(path)
    op = rng.randrange(4)
    if op == 0:
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200)))
    elif op == 1:  # a PNG that declares 30000 x 30000 in a few bytes
        ihdr = struct.pack(">IIBBBBB", 30000, 30000, 8, 0, 0, 0, 0)
        data = (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) +
                png_chunk(b"IDAT", zlib.compress(b"\0" * 1000)) + png_chunk(b"IEND", b""))
    elif op == 2 and data.startswith(b"P5"):  # netpbm: another declared size or maxval
        header, _, rest = data.partition(b"\n255\n")
        data = rng.choice([b"P5\n1 1\n255\n", b"P5\n640 480\n65535\n",
                           b"P5\n100000 100000\n255\n", b"P5\n-3 4\n255\n"]) + rest
    else:
        data = data[: len(data) // 2]
    write(path, data)
    return rel


CLASSES = {
    "byte flips": mutate_bytes,
    "truncated file": mutate_truncate,
    "CSV rows": mutate_lines,
    "CSV field values": mutate_field,
    "dataset.yaml values": mutate_yaml,
    "file system": mutate_filesystem,
    "images": mutate_image,
}


def run_case(args, case):
    rng = random.Random(args.seed * 1_000_003 + case)
    cls = list(CLASSES)[case % len(CLASSES)]
    command = COMMANDS[(case // len(CLASSES)) % len(COMMANDS)]
    # Beside the dataset: hard links need one file system (/tmp may be a tmpfs).
    work = tempfile.mkdtemp(prefix="vsfix-cli-fuzz-", dir=args.scratch)
    try:
        return run_in(args, case, rng, cls, command, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def copy_dataset(src, dst):
    try:
        shutil.copytree(src, dst, copy_function=os.link)
    except OSError:  # another file system, or no hard links: copy
        shutil.rmtree(dst, ignore_errors=True)
        shutil.copytree(src, dst)


def run_in(args, case, rng, cls, command, work):
    folder = os.path.join(work, "rec")
    copy_dataset(args.dataset, folder)
    what = CLASSES[cls](rng, folder, files_of(folder))
    argv = [args.vsfix, command, folder]
    if command == "replay":
        argv += ["--out", os.path.join(work, "out")]
    try:
        p = subprocess.run(argv, capture_output=True, timeout=args.timeout, stdin=subprocess.DEVNULL)
        rc, err = p.returncode, p.stderr.decode("utf-8", "replace")
        out = p.stdout.decode("utf-8", "replace")
    except subprocess.TimeoutExpired:
        rc, err, out = None, "", ""
    errors = [line for line in err.splitlines() if line.startswith("vsfix: ")]
    # Anything a crash handler, a sanitizer or std::terminate prints is a finding even when the
    # exit code looks right.
    alarming = any(word in err for word in ("internal error", "Sanitizer", "terminate called",
                                            "*** Abort", "Assertion", "core dumped"))
    if rc is None:
        verdict = "hung"
    elif rc < 0:
        verdict = "crashed"
    elif alarming:
        verdict = "internal" if "internal error" in err else "other"
    elif rc == 0:
        verdict = "accepted"
    elif rc == 2 and len(errors) == 1:
        verdict = "refused"
    elif command == "validate" and rc == 1 and not errors and out.strip():
        verdict = "refused"  # validate lists every problem on stdout and exits 1
    else:
        verdict = "internal" if "internal error" in err else "other"
    kept = ""
    if verdict in ("hung", "crashed", "internal", "other") and args.keep:
        kept = os.path.join(args.keep, f"case-{case:05d}")
        shutil.rmtree(kept, ignore_errors=True)
        shutil.copytree(work, kept, symlinks=True)
    return {"case": case, "class": cls, "command": command, "file": what, "verdict": verdict,
            "exit": rc, "stderr": err[-300:], "kept": kept}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--vsfix", required=True)
    ap.add_argument("--dataset", required=True, help="a small valid recording (left untouched)")
    ap.add_argument("--cases", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds per case before 'hung'")
    ap.add_argument("--json", help="write the table and the findings here")
    ap.add_argument("--keep", help="copy each finding's folder here")
    ap.add_argument("--scratch", help="folder for the cases' copies (default: beside the dataset)")
    args = ap.parse_args()
    if not args.scratch:
        args.scratch = os.path.dirname(os.path.abspath(args.dataset))
    if not os.path.isfile(os.path.join(args.dataset, "dataset.yaml")):
        sys.exit(f"cli_fuzz: {args.dataset}: not a dataset folder (no dataset.yaml)")

    results = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for i, r in enumerate(pool.map(lambda c: run_case(args, c), range(args.cases)), 1):
            results.append(r)
            if i % 250 == 0 or i == args.cases:
                print(f"cli_fuzz: {i}/{args.cases} cases", file=sys.stderr, flush=True)

    verdicts = ["accepted", "refused", "internal", "other", "crashed", "hung"]
    table = {}
    for cls in CLASSES:
        rows = [r for r in results if r["class"] == cls]
        table[cls] = {"cases": len(rows), **{v: sum(r["verdict"] == v for r in rows)
                                            for v in verdicts}}
    table["all"] = {k: sum(t[k] for t in table.values()) for k in ["cases"] + verdicts}
    print(f"{'mutation class':22s} {'cases':>6s} {'accepted':>9s} {'refused, 1 line':>16s} "
          f"{'internal':>9s} {'other':>6s} {'crashed':>8s} {'hung':>5s}")
    for cls, t in table.items():
        print(f"{cls:22s} {t['cases']:6d} {t['accepted']:9d} {t['refused']:16d} "
              f"{t['internal']:9d} {t['other']:6d} {t['crashed']:8d} {t['hung']:5d}")
    findings = [r for r in results if r["verdict"] not in ("accepted", "refused")]
    for r in findings[:20]:
        print(f"FINDING case {r['case']} ({r['class']}, {r['file']}, vsfix {r['command']}): "
              f"{r['verdict']} exit {r['exit']}: {r['stderr'].strip()[-200:]} {r['kept']}")
    if args.json:
        report = {"cases": args.cases, "seed": args.seed, "table": table, "findings": findings}
        if os.path.exists(args.json) and not os.path.isfile(args.json):
            # A device or a pipe (/dev/null, /dev/stdout): written into, never replaced.
            with open(args.json, "w") as f:
                json.dump(report, f, indent=1)
        else:
            tmp = args.json + ".partial"
            with open(tmp, "w") as f:
                json.dump(report, f, indent=1)
            os.replace(tmp, args.json)
    sys.exit(1 if findings else 0)


if __name__ == "__main__":
    main()
