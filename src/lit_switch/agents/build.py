"""Agent names, the model roles each one needs, and ``build_agent`` from loaded modules.

Roles (what ``evaluation.assemble`` loads from the registry):
  skills      the skill VAE whose q_psi and decoder act (fine-tuned unless finetune_skills=false)
  scan_vae    the fine-tuned skill VAE that scans the demo (switch_vae, switch_vae_stall)
  scan_oldvae the pretrained skill VAE that scans the demo (switch_oldvae)
  distance    the learned distance of the retrieval (retrieval.metric=learned)
  gcbc, bc, classifier
"""

from __future__ import annotations

from lit_switch.agents.base import Agent
from lit_switch.agents.fist import FISTAgent
from lit_switch.agents.flat import BCAgent, GCBCAgent, ReplayAgent
from lit_switch.agents.nearest import NearestNeighborAgent
from lit_switch.agents.switch import SwitchAgent
from lit_switch.errors import UserError
from lit_switch.specs.agents import AgentSettings

PAPER_ROLES: dict[str, tuple[str, ...]] = {  # the agents of the paper's tables, and the roles each needs
    "replay": (),
    "nn": (),
    "bc": ("bc",),
    "gcbc": ("gcbc", "distance"),
    "fist": ("skills", "distance"),
    "switch_cls": ("skills", "distance", "gcbc", "classifier"),
    "switch_vae": ("skills", "distance", "gcbc", "scan_vae"),
    "switch_oldvae": ("skills", "distance", "gcbc", "scan_oldvae"),
}
AGENTS = tuple(PAPER_ROLES)  # the rows of the paper's tables
# switching rules beyond the paper's (agents.switch): the classifier with hysteresis, or with a dwell,
# the relative scan (the acting skills against GCBC on the demo itself, no threshold), and the VAE
# scan with the hand-over on a stall (switch.vae_stall steps without progress along the demo)
VARIANTS: dict[str, tuple[str, ...]] = {"switch_cls_hyst": PAPER_ROLES["switch_cls"],
                                        "switch_cls_dwell": PAPER_ROLES["switch_cls"],
                                        "switch_rel": ("skills", "distance", "gcbc"),
                                        "switch_vae_stall": PAPER_ROLES["switch_vae"]}
# diagnostics of the skill path (the closed-loop probe's oracle rows): FIST with q_psi's mean z,
# and the decoder with z from q_phi of the demo's own window at the retrieved index
DIAGNOSTICS: dict[str, tuple[str, ...]] = {"fist_mean": ("skills", "distance"), "fist_oracle": ("skills", "distance")}
AGENT_ROLES: dict[str, tuple[str, ...]] = {**PAPER_ROLES, **VARIANTS, **DIAGNOSTICS}  # every agent name
# the component class each role must hold (a version of another component is refused)
ROLE_COMPONENT = {"skills": "skill_vae", "scan_vae": "skill_vae", "scan_oldvae": "skill_vae",
                  "distance": "distance", "gcbc": "gcbc", "bc": "bc", "classifier": "classifier"}


def check_agents(names) -> list[str]:
    """The agent names as str; a UserError for an unknown name or an empty list."""
    names = [str(n) for n in names]
    bad = [n for n in names if n not in AGENT_ROLES]
    if bad or not names:
        raise UserError(f"unknown agent(s) {bad or names}: agents=[...] takes {', '.join(AGENT_ROLES)}")
    return names


def roles_of(names, metric: str = "learned") -> list[str]:
    """The roles the agents ``names`` need, in a stable order (distance only for learned look-up)."""
    out: list[str] = []
    for n in check_agents(names):
        for r in AGENT_ROLES[n]:
            if r not in out and not (r == "distance" and metric != "learned"):
                out.append(r)
    return out


def retriever_args(settings: AgentSettings, models: dict) -> dict:
    """GoalRetriever keywords: horizon, metric, window, and the distance or GCBC's (else the skills') normaliser."""
    return {"horizon": settings.horizon, "metric": settings.metric, "window": settings.window,
            "distance": models.get("distance") if settings.metric == "learned" else None,
            "normalizer": models.get("gcbc", models.get("skills", models.get("bc")))}


def build_agent(name: str, models: dict, settings: AgentSettings, alphas: dict[str, float] | None = None,
                view: str = "positions") -> Agent:
    """The agent ``name`` from loaded ``models`` (role -> module); ``alphas`` for the VAE scans."""
    check_agents([name])
    alphas = alphas or {}
    if name == "replay":
        return ReplayAgent(view)
    if name == "nn":
        return NearestNeighborAgent(view)
    if name == "bc":
        return BCAgent(models["bc"])
    r = retriever_args(settings, models)
    if name == "gcbc":
        return GCBCAgent(models["gcbc"], r)
    skill = {"replan_every": settings.replan_every, "sample_z": settings.sample_z}
    if name == "fist":
        return FISTAgent(models["skills"], r, **skill)
    if name in ("fist_mean", "fist_oracle"):
        return FISTAgent(models["skills"], r, settings.replan_every, sample_z=False, name=name,
                         oracle=name == "fist_oracle")
    skill = {**skill, "stall": settings.stall}  # the switches' hand-over on a stall
    if name == "switch_rel":
        return SwitchAgent(name, "rel", models["skills"], models["gcbc"], r, **skill)
    if name in ("switch_cls", "switch_cls_hyst", "switch_cls_dwell"):
        return SwitchAgent(name, "cls", models["skills"], models["gcbc"], r, classifier=models["classifier"],
                           threshold=settings.cls_threshold, **skill,
                           hysteresis=settings.cls_hysteresis if name == "switch_cls_hyst" else 0.0,
                           dwell=settings.dwell if name == "switch_cls_dwell" else 0)
    if name == "switch_vae_stall":  # its own stall, whatever switch.stall gives the others
        skill = {**skill, "stall": settings.vae_stall}
    scan = models["scan_oldvae" if name == "switch_oldvae" else "scan_vae"]
    return SwitchAgent(name, "vae", models["skills"], models["gcbc"], r, scan_vae=scan, alpha=alphas[name], **skill)
