"""``pooled.md``: the pooled bases of one world (``paper.pool``), every number read from the pooled dict.

Per cell of Tables 2-5: the mean over every base's runs with its two-level interval (pretrainings,
then runs within them) and, beside it, the one-level interval (runs alone) and each base's own mean;
the share of the variance between pretrainings and what another split of runs and pretrainings
would give; the IQM and the probabilities of improvement, unpaired (rliable's) and paired.
"""

from __future__ import annotations

from lit_switch.paper import reference as ref
from lit_switch.paper.aggregate import projected_halfwidth
from lit_switch.paper.report import pct

DESIGNS = ((2, 5), (4, 8), (4, 10), (5, 10), (8, 8), (10, 10), (10, 20))  # (pretrainings, runs) compared


def _ci(ci) -> str:
    return f"[{100 * ci[0]:.0f}, {100 * ci[1]:.0f}]"


def _cell(c: dict | None) -> str:
    if c is None:
        return "–"
    return f"{pct(c['mean'])} {_ci(c['ci95'])} (runs {_ci(c['ci95_runs'])}; {len(c['runs'])})"


def _poi(v: dict | None) -> str:
    return "–" if v is None else f"{v['value']:.2f} [{v['ci95'][0]:.2f}, {v['ci95'][1]:.2f}]"


def cell_table(table: dict, per_base: dict, name: str) -> list[str]:
    agents = list(dict.fromkeys(a for row in table.values() for a in row))
    out = ["| task | agent | pooled [two-level] (runs [one-level]; runs) | " +
           " | ".join(f"base {b}" for b in per_base) + " |", "|---" * (3 + len(per_base)) + "|"]
    for t, row in table.items():
        for a in agents:
            if a not in row:
                continue
            means = [per_base[b].get(name, {}).get(t, {}).get(a) for b in per_base]
            out.append(f"| {t} | {ref.LABELS.get(a, a)} | {_cell(row[a])} | " + " | ".join(pct(m) for m in means) + " |")
    return out


def variance_lines(shares: dict) -> list[str]:
    if not shares:
        return ["(no table has runs on two pretrainings)"]
    out = ["| table | between pretrainings | within (demo, fine-tuning seed, episodes) | share between | cells |",
           "|---|---|---|---|---|"]
    for name, v in shares.items():
        out.append(f"| {name} | {v['between']:.4f} | {v['within']:.4f} | {100 * v['share']:.0f}% | {v['cells']} |")
    both = shares.get("tables2+4")
    if both:
        out += ["", "What another split buys, from the Tables 2+4 components (the mean cell's normal-approximation "
                "95% half-width, 1.96 sqrt(between / P + within / R)):", "",
                "| pretrainings P | runs R | half-width |", "|---|---|---|"]
        out += [f"| {p} | {r} | ±{100 * projected_halfwidth(both['between'], both['within'], p, r):.1f} points |"
                for p, r in DESIGNS]
    return out


def improvement_lines(aggs: dict, tasks: list[str]) -> list[str]:
    poi, paired = aggs.get("probability_of_improvement", {}), aggs.get("paired_probability_of_improvement", {})
    per, per_paired = (aggs.get("probability_of_improvement_per_task", {}),
                       aggs.get("paired_probability_of_improvement_per_task", {}))
    out = ["| comparison | estimate | all tasks | " + " | ".join(tasks) + " |", "|---" * (3 + len(tasks)) + "|"]
    for k in poi:
        x, _, y = k.partition(">")
        label = f"{ref.LABELS.get(x, x)} > {ref.LABELS.get(y, y)}"
        one = {**poi[k], "ci95": poi[k].get("ci95_runs", poi[k]["ci95"])}
        out.append(f"| {label} | unpaired, two-level | {_poi(poi[k])} | " +
                   " | ".join(_poi(per.get(t, {}).get(k)) for t in tasks) + " |")
        out.append(f"| | unpaired, one-level (rliable) | {_poi(one)} | " +
                   " | ".join(_poi(None if (w := per.get(t, {}).get(k)) is None else {**w, "ci95": w["ci95_runs"]})
                              for t in tasks) + " |")
        if k in paired:
            out.append(f"| | paired, two-level | {_poi(paired[k])} | " +
                       " | ".join(_poi(per_paired.get(t, {}).get(k)) for t in tasks) + " |")
    return out


def iqm_lines(iqm: dict) -> list[str]:
    out = ["| agent | IQM | two-level 95% | one-level 95% |", "|---|---|---|---|"]
    for a, v in iqm.items():
        out.append(f"| {ref.LABELS.get(a, a)} | {pct(v['value'])} | {_ci(v['ci95'])} | {_ci(v.get('ci95_runs', v['ci95']))} |")
    return out


def document(pooled: dict, sources: list[str], command: str, docs: str = "") -> str:
    pr, T, A = pooled["protocol"], pooled["tables"], pooled["aggregates"]
    tasks = [*T["table2"], *T["table4"]]
    L = ["# Pooled bases: every base's runs of Tables 2-5 as one set of cells", "",
         f"Written by `{command}` from {', '.join(f'`{s}`' for s in sources)}; do not edit by hand. "
         f"How the intervals are made: [protocol.md]({docs}protocol.md#intervals-and-aggregates).", "",
         f"- Preset `{pooled['preset']}`; bases {', '.join(str(b) for b in pooled['bases'])} (`paper.seed`); each "
         "base's results.md names the world and the commits its runs came from (pooled.json lists them).",
         f"- A cell holds up to {pr['runs']} runs over {pr['pretrainings']} pretrainings ({pr['episodes']} test "
         "episodes per run). Cell: **mean [two-level 95% interval]** (the pretrainings resampled, then the runs "
         "within each), then the one-level interval (the runs alone, as each base's results.md gives it) and the "
         "number of runs; both hold at least the Wilson interval over the pooled episodes. Each base's own mean beside it.",
         *([f"- **Partial**: {len(pooled['missing'])} jobs of the bases' plans are not done; their cells hold fewer runs."]
           if pooled.get("missing") else []),
         ""]
    for name, title in (("table2", "Table 2: fine-tuned on one demo, Tasks 1-3"), ("table4", "Table 4: Tasks 4-5"),
                        ("table3", "Table 3: skills not fine-tuned, Tasks 1-3"), ("table5", "Table 5: skills not fine-tuned, Tasks 4-5")):
        if T.get(name):
            L += [f"## {title}", "", *cell_table(T[name], pooled["per_base"], name), ""]
    L += ["## Between pretrainings", "",
          "The share of the runs' variance that lies between pretrainings (one-way random-effects components per "
          "cell, the mean over the table's cells; the no-learning rows left out). A large share says more "
          "pretrainings narrow the intervals more than more runs on the same ones.", "",
          *variance_lines(A.get("variance_share", {})), ""]
    if "iqm" in A:
        L += ["## IQM over Tables 2 and 4", "", *iqm_lines(A["iqm"]), ""]
    if A.get("probability_of_improvement"):
        L += ["## Probability of improvement over Tables 2 and 4", "",
              "P(X > Y) with its 95% interval. Unpaired: rliable's, every run of X against every run of Y of a task. "
              "Paired: each run's X against the same run's Y (one demo, one fine-tuning seed, one set of episodes). "
              "An improvement the runs support: the lower bound above 0.5 (every interval is floored: "
              f"[protocol.md]({docs}protocol.md#floors)).", "", *improvement_lines(A, tasks), ""]
    return "\n".join(L) + "\n"
