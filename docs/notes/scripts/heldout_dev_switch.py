"""Switching rules and thresholds on the development protocol's held-out sequences.

Reads the development draw and its per-run results from a ``results.json`` that ``lit-switch
paper ... 'paper.heldout.protocols=[development]'`` wrote, then evaluates each setting below on
the models those jobs fine-tuned (the same run overrides, so the same aliases, demos and
development episodes), and prints, per setting, the mean success over the runs of each
sequence and rliable's probability of improvement over GCBC and FIST (from the same
results.json), pooled over the sequences of ``--where``. Last line: one JSON object.

Every setting reads the same episodes: choosing the best of them on these runs is biased
upward, which is why the choice is then read once on the test protocol.

    PYTHONPATH=src .venv/bin/python docs/notes/scripts/heldout_dev_switch.py /tmp/heldout-dev/results.json
"""

from __future__ import annotations

import argparse
import json

import numpy as np

SETTINGS = [  # (label, agent, overrides); "as run" rows come from results.json itself
    ("switch_vae alpha x0.5", "switch_vae", ("switch.auto_scale=0.5",)),
    ("switch_vae alpha x2", "switch_vae", ("switch.auto_scale=2.0",)),
    ("switch_oldvae alpha x0.5", "switch_oldvae", ("switch.auto_scale=0.5",)),
    ("switch_oldvae alpha x2", "switch_oldvae", ("switch.auto_scale=2.0",)),
    ("switch_cls threshold 0.3", "switch_cls", ("switch.cls_threshold=0.3",)),
    ("switch_cls_hyst", "switch_cls_hyst", ()),
    ("switch_cls_dwell", "switch_cls_dwell", ()),
    ("switch_rel", "switch_rel", ()),
]
AS_RUN = ("switch_cls", "switch_oldvae", "switch_vae", "fist", "gcbc")


def _evaluate(seq: str, overrides: tuple[str, ...], agents: list[str], extra: tuple[str, ...]) -> dict[str, float]:
    from lit_switch.config import load_config
    from lit_switch.stages.evaluate import run_evaluation
    from lit_switch.stages.resolve import evaluate_spec

    cfg = load_config(["preset=default", f"task={seq}", "demos=1", *overrides, f"agents=[{','.join(agents)}]",
                       *extra, "trainer.progress_bar=false"])
    res = run_evaluation(evaluate_spec(cfg))
    return {a: float(res["agents"][a]["success_rate"]) for a in agents}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="results.json of the development-sequence run")
    ap.add_argument("--where", default="not_in_play", choices=["in_play", "not_in_play"])
    ap.add_argument("--only", nargs="*", default=None, help="labels of SETTINGS to run (default: all)")
    args = ap.parse_args()

    from lit_switch.config import load_config
    from lit_switch.paper import aggregate as A
    from lit_switch.paper import jobs as J

    res = json.loads(open(args.results).read())
    table = res["tables"][f"heldout_dev_{args.where}"]
    seqs = list(table)
    cfg = load_config(["preset=default"])
    grid = J.grid(cfg.paper, int(cfg.seed))
    scores: dict[str, dict[str, list[float]]] = {}  # label -> seq -> per-run success
    for a in AS_RUN:
        scores[f"{a} (as run)"] = {s: [r["success"] for r in table[s][a]["runs"]] for s in seqs}
    by_extra: dict[tuple, list] = {}  # settings that share overrides share one evaluation
    for label, agent, extra in SETTINGS:
        if args.only is None or label in args.only:
            by_extra.setdefault(extra, []).append((label, agent))
    for seq in seqs:
        for run in grid:
            over = J._run("development", cfg.paper, run)
            for extra, items in by_extra.items():
                got = _evaluate(seq, over, sorted({a for _, a in items}), extra)
                for label, agent in items:
                    scores.setdefault(label, {}).setdefault(seq, []).append(got[agent])
    boot = cfg.paper.bootstrap
    mat = {k: np.array([v[s] for s in seqs]).T for k, v in scores.items()}  # runs x sequences
    base = {"gcbc": mat["gcbc (as run)"], "fist": mat["fist (as run)"]}
    pairs = {f"{k}>{b}": (m, base[b]) for k, m in mat.items() if not k.startswith(("gcbc", "fist")) for b in base}
    poi = A.probability_of_improvement(pairs, int(boot.reps), int(boot.seed))
    out = {}
    print(f"sequences ({args.where}): {', '.join(seqs)}; {len(grid)} runs each, {cfg.paper.episodes} episodes per run")
    print("| setting | " + " | ".join(seqs) + " | mean | P(> GCBC) | P(> FIST) |")
    print("|---|" + "---|" * (len(seqs) + 3))
    for k, m in mat.items():
        row = [f"{100 * np.mean(m[:, i]):.0f}%" for i in range(len(seqs))]
        cells = {}
        for b in ("gcbc", "fist"):
            p = poi.get(f"{k}>{b}")
            cells[b] = "" if p is None else f"{p['value']:.2f} [{p['ci95'][0]:.2f}, {p['ci95'][1]:.2f}]"
        print(f"| {k} | " + " | ".join(row) + f" | {100 * np.mean(m):.0f}% | {cells['gcbc']} | {cells['fist']} |")
        out[k] = {"per_sequence": {s: [float(x) for x in m[:, i]] for i, s in enumerate(seqs)}, "mean": float(np.mean(m)),
                  **{f"poi_over_{b}": poi.get(f"{k}>{b}") for b in ("gcbc", "fist")}}
    print(json.dumps({"name": "heldout_dev_switch", "where": args.where, "sequences": seqs, "settings": out}))


if __name__ == "__main__":
    main()
