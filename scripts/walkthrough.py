"""A newcomer's walk: the README's commands, as printed, on a fresh clone, with a stopwatch.

Clones the repository (``--repo``, default this checkout) into ``--dir`` (default a new temp
folder), then runs every ```bash block of README.md in order, one command at a time, in one
bash session per block from the clone's root (so ``export`` and ``source`` carry within a
block), and every ```python block with the clone's ``.venv/bin/python``. Prints, per command,
its wall time, exit code and last output line, and as the LAST line one JSON object with the
total. Exits 1 at the first failing command.

    .venv/bin/python scripts/walkthrough.py [--dir /tmp/walk] [--skip 'make all']   # make walkthrough
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_blocks(text: str) -> list[tuple[str, list[str]]]:
    """[(language, commands)] of the README's ```bash / ```python blocks, in order.

    A bash command is one line without its trailing ``# comment`` (continuation lines with ``\\``
    joined); comment-only lines are dropped; a python block is one command (the whole snippet).
    """
    out = []
    for lang, body in re.findall(r"```(bash|python)\n(.*?)```", text, flags=re.S):
        if lang == "python":
            out.append((lang, [body]))
            continue
        cmds, cur = [], ""
        for line in body.splitlines():
            line = re.sub(r"\s+#.*$", "", line) if not line.lstrip().startswith("#") else ""
            if not line.strip():
                continue
            part = line.strip() if cur else line
            cur += part.rstrip("\\").rstrip() + " " if line.endswith("\\") else part
            if not line.endswith("\\"):
                cmds.append(cur.strip())
                cur = ""
        out.append((lang, cmds))
    return out


def run_block(lang: str, cmds: list[str], cwd: Path, skip: set[str]) -> list[dict]:
    rows = []
    if lang == "python":
        cmds = [("python", c) for c in cmds]
    else:
        cmds = [("bash", c) for c in cmds]
    env_prefix: list[str] = []  # exports and sources carry to the next commands of the block
    for kind, cmd in cmds:
        label = cmd if kind == "bash" else "python <<README snippet>>"
        if cmd in skip:
            rows.append({"command": label, "rc": None, "s": 0.0, "last": "skipped (--skip)"})
            continue
        t0 = time.perf_counter()
        if kind == "python":
            p = subprocess.run([str(cwd / ".venv/bin/python"), "-c", cmd], cwd=cwd, capture_output=True, text=True)
        else:
            p = subprocess.run(["bash", "-c", "set -e; " + "; ".join([*env_prefix, cmd])], cwd=cwd,
                               capture_output=True, text=True)
            if cmd.startswith(("export ", "source ", ". ")):
                env_prefix.append(cmd)
        lines = (p.stdout + p.stderr).strip().splitlines()
        rows.append({"command": label, "rc": p.returncode, "s": round(time.perf_counter() - t0, 1),
                     "last": lines[-1][:160] if lines else ""})
        print(f"{rows[-1]['s']:>8.1f} s  rc {p.returncode}  {label}\n            -> {rows[-1]['last']}", flush=True)
        if p.returncode != 0:
            print("\n".join(lines[-30:]), file=sys.stderr)
            break
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repo", default=str(ROOT))
    ap.add_argument("--dir", type=Path, default=None)
    ap.add_argument("--skip", action="append", default=[], help="a README command not to run (e.g. 'make all')")
    a = ap.parse_args()
    where = a.dir or Path(tempfile.mkdtemp(prefix="walk-")) / "lit-switch"
    t0 = time.perf_counter()
    subprocess.run(["git", "clone", "-q", a.repo, str(where)], check=True)
    print(f"cloned into {where}", flush=True)
    rows = []
    for lang, cmds in readme_blocks((where / "README.md").read_text()):
        got = run_block(lang, cmds, where, set(a.skip))
        rows += got
        if any(r["rc"] not in (0, None) for r in got):
            break
    ok = all(r["rc"] in (0, None) for r in rows)
    print(json.dumps({"name": "walkthrough", "ok": ok, "commands": len(rows), "total_s": round(time.perf_counter() - t0, 1),
                      "steps": rows}))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
