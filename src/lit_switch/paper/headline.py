"""The README's headline table, written from ``results.json`` between two marker lines.

``make paper`` (``paper.readme``; ``paper.readme_block`` names the block, one per world) replaces what
lies between the block's two markers in the README with the runs-and-intervals table of Tables 2 and 4 and the paper's numbers
beside it, and a one-line protocol. No commit or run id goes there (``results.md`` names them). ``res`` is
one base's ``results.json`` or the pooled bases' dict (``paper.pool``), whose protocol names its bases.
"""

from __future__ import annotations

from pathlib import Path

from lit_switch.errors import UserError
from lit_switch.paper import reference as ref
from lit_switch.paper.report import pct


def markers(block: str = "results") -> tuple[str, str]:
    """The two marker lines of a README block (``paper.readme_block``: one per world)."""
    return f"<!-- {block}:begin -->", f"<!-- {block}:end -->"


BEGIN, END = markers()


def _cell(c: dict | None) -> str:
    return "–" if c is None else f"{pct(c['mean'])} [{100 * c['ci95'][0]:.0f}, {100 * c['ci95'][1]:.0f}]"


def lines(res: dict) -> list[str]:
    """The block: one row per agent, one column per task of Tables 2 and 4, the paper's rows below."""
    main = {**res["tables"]["table2"], **res["tables"]["table4"]}
    tasks = list(main)
    if not tasks:
        return ["(no results yet: run `make paper`)"]
    pr, best = res["protocol"], res["aggregates"].get("best_switch", {})
    declared = pr["declared"]
    rows = [("declared: " + ref.LABELS[declared], lambda t: main[t].get(declared)),
            ("best Switch (max of 3)", lambda t: main[t].get(best.get(t, ""))),
            ("GCBC", lambda t: main[t].get("gcbc")), ("FIST", lambda t: main[t].get("fist")),
            ("replay (the demo open loop)", lambda t: main[t].get("replay"))]
    out = ["| | " + " | ".join(tasks) + " |", "|---" * (len(tasks) + 1) + "|"]
    out += [f"| {name} | " + " | ".join(_cell(get(t)) for t in tasks) + " |" for name, get in rows]
    paper = {"paper: best Switch": lambda t: max((ref.FINETUNED[v][t][0] for v in ("switch_cls", "switch_oldvae", "switch_vae")
                                                  if t in ref.FINETUNED[v]), default=None),
             "paper: GCBC": lambda t: ref.FINETUNED["gcbc"].get(t, (None,))[0],
             "paper: FIST": lambda t: ref.FINETUNED["fist"].get(t, (None,))[0]}
    out += [f"| {name} | " + " | ".join("–" if (v := get(t)) is None else f"{v:.0f}%" for t in tasks) + " |"
            for name, get in paper.items()]
    poi = res["aggregates"].get("probability_of_improvement", {})
    paired = res["aggregates"].get("paired_probability_of_improvement", {})

    def p(v):
        return f"{v['value']:.2f} [{v['ci95'][0]:.2f}, {v['ci95'][1]:.2f}]"

    vs = [f"P({ref.LABELS[declared]} > {ref.LABELS[b]}) = {p(poi[k])}" + (f", paired {p(paired[k])}" if k in paired else "")
          for b in ("gcbc", "fist") if (k := f"{declared}>{b}") in poi]
    n_p = pr["pretrainings"]
    over = (f"{pr['bases']} bases, {pr['runs']} runs, {n_p} pretrainings" if pr.get("bases", 1) > 1 else
            f"{pr['runs']} runs, {n_p} pretraining{'s' if n_p != 1 else ''}")
    out += ["", f"Success, mean per cell over {over} (a test demo and a fine-tuning seed per run, {pr['episodes']} "
            "test episodes each) with its 95% interval: the two-level bootstrap (the pretrainings resampled, then "
            "the runs within each), at least the Wilson interval over the pooled episodes; held-out test demos and "
            "episodes, every choice made on the development protocol."
            + (f" Over Tables 2 and 4: {'; '.join(vs)}." if vs else "")]
    if res.get("missing"):
        out += ["", f"**Partial**: {len(res['missing'])} jobs of the plan are not done yet (results.md names them); "
                "their cells read –, and `make paper` runs them."]
    return out


def check(readme: Path, block: str = "results") -> None:
    """A UserError unless ``readme`` holds the block's two markers in order (checked before any job runs)."""
    begin, end = markers(block)
    text = readme.read_text() if readme.is_file() else ""
    if begin not in text or end not in text or text.index(begin) > text.index(end):
        raise UserError(f"{readme} has no '{begin}' ... '{end}' block for the headline table: add the two lines, "
                        "or set paper.readme=null")


def write(readme: Path, res: dict, block: str = "results") -> None:
    """Replace the README's block with ``lines(res)``; a UserError if the markers are missing."""
    check(readme, block)
    begin, end = markers(block)
    head, _, rest = readme.read_text().partition(begin)
    _, _, tail = rest.partition(end)
    tmp = readme.with_name(readme.name + ".tmp")
    tmp.write_text(head + begin + "\n" + "\n".join(lines(res)) + "\n" + end + tail)
    tmp.replace(readme)
