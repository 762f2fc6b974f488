"""Which code made a result: a content digest of ``src/`` and ``configs/``, and the git commit.

The digest goes into every reuse key (``paper.runner.job_key``, ``stages.finetune.finetune_key``):
the same code always gives the same key, and a changed line of code or config makes the next
``make paper`` run the job again instead of reusing a run older code made. The commit (with
``+dirty`` where ``src/`` or ``configs/`` differ from it) is what ``results.md`` names.
"""

from __future__ import annotations

import functools
import hashlib
import subprocess
from pathlib import Path

from lit_switch.config import project_root

CODE_DIRS = ("src", "configs")
SKIP = ("__pycache__", ".egg-info")


def code_files(root: Path) -> list[Path]:
    """The files the digest covers, in a stable order (bytecode and build metadata left out)."""
    out = []
    for d in CODE_DIRS:
        out += [p for p in (root / d).rglob("*") if p.is_file() and not any(s in part for part in p.parts for s in SKIP)
                and p.suffix != ".pyc"]
    return sorted(out, key=lambda p: p.relative_to(root).as_posix())


def digest_of(root: Path) -> str:
    """16 hex digits of sha256 over the relative path and bytes of every file of ``code_files``."""
    h = hashlib.sha256()
    for p in code_files(root):
        h.update(p.relative_to(root).as_posix().encode() + b"\0")
        h.update(p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


@functools.cache
def code_digest() -> str:
    """``digest_of`` the project root (computed once per process)."""
    return digest_of(project_root())


@functools.cache
def git_commit() -> str | None:
    """HEAD's commit (``+dirty`` where src/ or configs/ differ from it), None outside a git checkout."""
    root = project_root()
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--", *CODE_DIRS], cwd=root, capture_output=True,
                               text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
