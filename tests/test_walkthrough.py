"""The walkthrough replays the README as printed: its parser finds every bash and python block,
one command per line (comments and continuations handled), and the first two commands are the
README's promise (`make all`, `make test`)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("walkthrough", ROOT / "scripts" / "walkthrough.py")
walkthrough = importlib.util.module_from_spec(spec)
spec.loader.exec_module(walkthrough)


def test_the_parser_splits_blocks_into_commands():
    text = "x\n```bash\nmake all   # builds\n# a comment\nfoo \\\n  --bar  # tail\n```\n```python\nprint(1)\n```\n"
    assert walkthrough.readme_blocks(text) == [("bash", ["make all", "foo --bar"]), ("python", ["print(1)\n"])]


def test_the_readme_starts_with_its_two_commands_and_activates_the_venv_before_python():
    blocks = walkthrough.readme_blocks((ROOT / "README.md").read_text())
    assert blocks[0] == ("bash", ["make all", "make test"])
    for lang, cmds in blocks[1:]:
        if lang == "bash" and any(c.startswith(("python", "lit-switch")) for c in cmds):
            assert cmds[0] == "source .venv/bin/activate", cmds  # a newcomer's shell has no venv on PATH


def test_a_block_runs_with_exports_carried_and_stops_at_a_failure(tmp_path):
    rows = walkthrough.run_block("bash", ["export X=7", 'test "$X" = 7', "false", "echo never"], tmp_path, set())
    assert [r["rc"] for r in rows] == [0, 0, 1]
