#!/usr/bin/env python3
"""Adversarial audit of the swarmfield binary, category by category, as a careful user would
try it: every run must end with exit 0, or exit 2 (bad input, I/O) / 130 (interrupted) with one
`error:` line, never a panic, a hang or a lost finished result. Prints one table row per
category (runs, kept, broke) and the first failures of each.

    python3 tools/audit.py [--bin target/release/swarmfield] [--quick]

Not part of CI (it takes minutes); its categories are those of the hardening issues.
"""
import argparse
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, SWARMFIELD_BACKEND="cpu")
ENV.pop("SWARMFIELD_KILL_AT_WRITE", None)


class Category:
    def __init__(self, name):
        self.name, self.runs, self.broke = name, 0, []

    def check(self, ok, what):
        self.runs += 1
        if not ok:
            self.broke.append(what)


def run(bin_, args, timeout=120, stdout=subprocess.DEVNULL, preexec=None, stdin=subprocess.DEVNULL):
    t0 = time.time()
    try:
        p = subprocess.run([bin_] + args, stdout=stdout, stderr=subprocess.PIPE, stdin=stdin,
                           env=ENV, timeout=timeout, preexec_fn=preexec)
        return p.returncode, p.stderr.decode(errors="replace"), time.time() - t0
    except subprocess.TimeoutExpired:
        return None, "timeout", time.time() - t0


def clean_exit(code, err):
    """Exit 0, or 2/130 with exactly one `error:` line and no panic."""
    if code is None or "panicked" in err or code == 101:
        return False
    if code == 0:
        return True
    errors = [l for l in err.splitlines() if l.startswith("error:")]
    return code in (1, 2, 130) and len(errors) == 1


def results(d):
    """The files of a run directory, JSON documents without wall-clock keys."""
    out = {}
    for name in sorted(os.listdir(d)):
        p = os.path.join(d, name)
        if name == ".swarmfield.lock" or not os.path.isfile(p):
            continue
        data = open(p, "rb").read()
        if name.endswith(".json"):
            def strip(v):
                if isinstance(v, dict):
                    return {k: strip(x) for k, x in v.items()
                            if k != "wall_s" and not k.endswith("_per_s")}
                if isinstance(v, list):
                    return [strip(x) for x in v]
                return v
            data = json.dumps(strip(json.loads(data)), sort_keys=True).encode()
        out[name] = data
    return out


def scenario_mutants(bin_, tmp, quick):
    c = Category("scenario mutants (run, sweep, robustness)")
    files = sorted(f for f in os.listdir(os.path.join(ROOT, "scenarios")) if f.endswith(".toml"))
    extremes = ["0.0", "-0.0", "1e-300", "1e300", "-1.0", "nan", "inf", "-inf", "3", "[1.0, 2.0, 3.0]", "\"x\""]
    rng = random.Random(1)
    for f in files:
        text = open(os.path.join(ROOT, "scenarios", f)).read()
        lines = text.splitlines()
        numeric = [i for i, l in enumerate(lines) if re.match(r"^\s*\w+\s*=\s*[-\d\[]", l)]
        picks = rng.sample(numeric, min(len(numeric), 4 if quick else 12))
        for i in picks:
            key = lines[i].split("=")[0].strip()
            for x in rng.sample(extremes, 3 if quick else 6):
                m = list(lines)
                m[i] = f"{key} = {x}"
                p = os.path.join(tmp, "m.toml")
                open(p, "w").write("\n".join(m) + "\n")
                for args in (["run", p], ["sweep", p, "--candidates", "2", "--fields", "1", "-q"],
                             ["robustness", p, "--vary", "params.k_c=1,2", "--fields", "1", "-q",
                              "--out", os.path.join(tmp, "rob"), "--force"]):
                    code, err, _ = run(bin_, args, timeout=180)
                    c.check(clean_exit(code, err), f"{f} line {i + 1} `{key} = {x}` {args[0]}: {code} {err.strip()[:200]}")
    return c


def flags(bin_, tmp, quick):
    c = Category("flags")
    bad = ["-1", "0", "nan", "inf", "1e300", "", "abc", "-0", "1.5"]
    cases = {
        "sweep": ["--candidates", "--fields", "--seed", "--c1", "--c2", "--wc", "--threads", "--top",
                  "--eta", "--first-block", "--population", "--sigma0", "--shard", "--param",
                  "--wp-range", "--include", "--obstacles", "--objectives", "--pick"],
        "robustness": ["--vary", "--fields", "--repeats", "--seed", "--threads"],
        "run": ["--weights", "--controller", "--every", "--c1"],
        "validate": ["--random-fields", "--seed", "--threads"],
        "reproduce": ["--budget", "--seed"],
    }
    # Small defaults, so that a value a flag accepts runs in a second.
    base = {
        "sweep": ["--candidates", "2", "--fields", "1"],
        "robustness": ["--vary", "params.k_c=1", "--fields", "1"],
        "run": [],
        "validate": ["--random-fields", "1"],
        "reproduce": ["--calibrate", "--budget", "1"],
    }
    for cmd, fl in cases.items():
        for f in fl:
            for x in (bad[:4] if quick else bad):
                rest = []
                b = base[cmd]
                i = 0
                while i < len(b):  # the base without the flag under test
                    if b[i] == f:
                        i += 2
                        continue
                    rest.append(b[i])
                    i += 1
                args = [cmd] + rest + [f, x]
                if cmd != "run":
                    args += ["--out", os.path.join(tmp, "flag")]
                code, err, _ = run(bin_, args, timeout=120)
                # A value the flag accepts may run: then it must end cleanly; a refusal is one line.
                c.check(clean_exit(code, err), f"{' '.join(args[:-2] if cmd != 'run' else args)}: {code} {err.strip()[:200]}")
                shutil.rmtree(os.path.join(tmp, "flag"), ignore_errors=True)
    return c


def kills(bin_, tmp, quick):
    c = Category("kills at random times, then --resume")
    rng = random.Random(2)
    jobs = [
        ["sweep", "--candidates", "6000", "--fields", "2", "--seed", "3", "-q"],
        ["sweep", "--strategy", "halving", "--candidates", "512", "--fields", "16", "--seed", "2", "-q"],
        ["sweep", "--strategy", "cmaes", "--candidates", "120", "--fields", "8", "--seed", "2", "-q"],
        ["robustness", "--vary", "sensing.position_sigma=0,0.05,0.1", "--fields", "16", "--repeats", "2", "-q"],
    ]
    for job in jobs:
        ref = os.path.join(tmp, "ref")
        shutil.rmtree(ref, ignore_errors=True)
        code, err, full = run(bin_, job + ["--out", ref], timeout=600)
        if code != 0:
            c.check(False, f"{job[:3]} reference failed: {err[:200]}")
            continue
        want = results(ref)
        for k in range(4 if quick else 12):
            d = os.path.join(tmp, f"kill{k}")
            shutil.rmtree(d, ignore_errors=True)
            p = subprocess.Popen([bin_] + job + ["--out", d], env=ENV, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
            time.sleep(rng.uniform(0.0, full))
            p.send_signal(signal.SIGKILL)
            p.wait()
            code, err, _ = run(bin_, job + ["--out", d, "--resume"], timeout=600)
            if code == 2:  # refused: nothing finished was there; a plain rerun must work
                code, err, _ = run(bin_, job + ["--out", d, "--force"], timeout=600)
            c.check(code == 0 and results(d) == want, f"{job[:3]} kill {k}: {code} {err.strip()[:200]}")
            shutil.rmtree(d, ignore_errors=True)
    return c


def outputs(bin_, tmp, quick):
    c = Category("unwritable stdout, full disk, two processes")
    cmds = [
        ["run"], ["sweep", "--candidates", "40", "--fields", "2", "--plot"],
        ["robustness", "--vary", "params.k_c=1,2", "--fields", "2"],
        ["validate", "--random-fields", "2"], ["compare"],
    ]
    for cmd in cmds:
        for how in ("full", "closed"):
            d = os.path.join(tmp, "o")
            shutil.rmtree(d, ignore_errors=True)
            args = cmd + ["--out", d]
            if how == "full":
                with open("/dev/full", "w") as full:
                    code, err, _ = run(bin_, args, stdout=full)
            else:
                p = subprocess.Popen([bin_] + args, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
                p.stdout.close()
                err = p.stderr.read().decode(errors="replace")
                code = p.wait()
            # The files are the result: they are all there however stdout fared.
            ref = os.path.join(tmp, "oref")
            shutil.rmtree(ref, ignore_errors=True)
            run(bin_, args[:-1] + [ref])
            same = sorted(os.listdir(ref)) == sorted(os.listdir(d)) if os.path.isdir(d) else False
            c.check(clean_exit(code, err) and same, f"{cmd[0]} stdout {how}: {code} {err.strip()[:200]}")
    # Full disk: file-size limits from 1 block up.
    for cmd in (["sweep", "--candidates", "300", "--fields", "2", "--plot"], ["robustness", "--vary", "params.k_c=1,2", "--fields", "2"]):
        blocks = 1
        while blocks < 4096:
            d = os.path.join(tmp, f"disk{blocks}")
            lim = lambda b=blocks: (signal.signal(signal.SIGXFSZ, signal.SIG_IGN), __import__("resource").setrlimit(__import__("resource").RLIMIT_FSIZE, (b * 512, b * 512)))
            code, err, _ = run(bin_, cmd + ["--out", d, "-q"], preexec=lim)
            c.check(clean_exit(code, err), f"{cmd[0]} {blocks} blocks: {code} {err.strip()[:200]}")
            if code == 0:
                break
            code2, err2, _ = run(bin_, cmd + ["--out", d, "-q", "--resume"])
            c.check(clean_exit(code2, err2), f"{cmd[0]} resume after {blocks} blocks: {code2} {err2.strip()[:200]}")
            blocks *= 2
    # Two processes on one directory.
    d = os.path.join(tmp, "two")
    a = subprocess.Popen([bin_, "sweep", "--candidates", "20000", "--fields", "2", "-q", "--out", d],
                         env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(1.0)
    code, err, _ = run(bin_, ["sweep", "--candidates", "20", "--fields", "2", "-q", "--out", d, "--force"])
    a.kill()
    a.wait()
    c.check(code == 2 and "pid" in err and clean_exit(code, err), f"second process: {code} {err.strip()[:200]}")
    return c


def interrupts(bin_, tmp, quick):
    c = Category("Ctrl-C (SIGINT) within 2 s")
    cmds = [
        ["sweep", "--candidates", "200000", "--fields", "4", "-q"],
        ["robustness", "--vary", "params.k_c=1,2,4", "--fields", "200000", "-q"],
        ["validate", "--random-fields", "2000"],
        ["reproduce"],
        ["reproduce", "--calibrate"],
        ["sweep", "--strategy", "cmaes", "--candidates", "100000", "--fields", "8", "-q"],
    ]
    rng = random.Random(3)
    for cmd in cmds:
        for k in range(2 if quick else 4):
            d = os.path.join(tmp, f"int{k}")
            shutil.rmtree(d, ignore_errors=True)
            p = subprocess.Popen([bin_] + cmd + ["--out", d], env=ENV, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.PIPE)
            time.sleep(rng.uniform(0.5, 3.0))
            t0 = time.time()
            p.send_signal(signal.SIGINT)
            try:
                _, errb = p.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                _, errb = p.communicate()
            dt = time.time() - t0
            err = errb.decode(errors="replace")
            c.check(dt < 2.0 and clean_exit(p.returncode, err), f"{cmd[:2]} SIGINT: exit {p.returncode} after {dt:.2f} s: {err.strip()[-200:]}")
    return c


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "swarmfield"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", default="")
    a = ap.parse_args()
    cats = [scenario_mutants, flags, kills, outputs, interrupts]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for f in cats:
            if a.only and a.only not in f.__name__:
                continue
            t0 = time.time()
            c = f(a.bin, tmp, a.quick)
            rows.append(c)
            print(f"{c.name}: {c.runs} runs, {c.runs - len(c.broke)} kept, {len(c.broke)} broke ({time.time() - t0:.0f} s)", flush=True)
            for b in c.broke[:8]:
                print("   ", b, flush=True)
    print("\n| category | runs | kept | broke |\n|---|---|---|---|")
    for c in rows:
        print(f"| {c.name} | {c.runs} | {c.runs - len(c.broke)} | {len(c.broke)} |")
    return 1 if any(c.broke for c in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
