"""Which registered versions the agents use, loading them, and the VAE scans' thresholds
(``assemble``: all three, for the evaluation and the probe).

Per role (``agents.build``): an explicit ``evaluate.models.<role>`` URI wins; else the
fine-tuned alias ``<task>-<N>demo-s<seed>`` (``ModelsSpec.finetuned``) where that component has it,
else the source alias (``ModelsSpec.source``: ``pretrained``, ``pretrained-smoke``, ``pretrained-ideal-<task>``, ...).
An explicit ``evaluate.models.<role>`` may also be a folder written by ``lit-switch models pull``
(its weights-only form is loaded: nothing is unpickled).
``skills`` is the fine-tuned skill VAE unless ``finetune_skills=false``; ``scan_oldvae`` is
always the source version; ``scan_vae`` the fine-tuned one.
"""

from __future__ import annotations

import functools

import numpy as np
import torch
from omegaconf import DictConfig

from lit_switch.agents.build import ROLE_COMPONENT
from lit_switch.agents.scan import calibrate_alpha, windows
from lit_switch.data.trajectory import Trajectory, state_view
from lit_switch.errors import UserError
from lit_switch.registry.load import load_version
from lit_switch.registry.pull import load_pulled, pulled_info, require_pulled
from lit_switch.registry.store import client
from lit_switch.specs.agents import AgentSettings
from lit_switch.specs.evaluation import EvaluationSpec
from lit_switch.specs.models import ModelsSpec
from lit_switch.specs.store import Store

CLASS_OF = {"skill_vae": "SkillVAE", "distance": "Distance", "gcbc": "GCBC", "bc": "BC", "classifier": "Classifier"}


def aliases(store: Store | DictConfig, name: str) -> dict[str, str]:
    """alias -> version of the registered model ``name`` ({} if it is not registered)."""
    from mlflow.exceptions import MlflowException

    try:
        return dict(client(store).get_registered_model(name).aliases or {})
    except MlflowException:
        return {}


FINETUNED_ROLES = ("skills", "scan_vae", "distance", "gcbc", "bc", "classifier")  # scan_oldvae: always the source


def resolve_uris(spec: ModelsSpec, roles) -> dict[str, str]:
    """role -> ``models:/<name>/<version>`` for every role (see the module docstring).

    ``evaluate.alias`` replaces the fine-tuned alias (components without it fall back to the
    source alias; ``scan_oldvae`` always gets the source). With ``demos > 0`` and no role
    finding the fine-tuned alias, this is an error: evaluating ``@pretrained`` under a
    one-demo label would mislead.
    """
    src, ft = spec.source, spec.finetuned
    out, got_ft = {}, False
    for role in roles:
        explicit = spec.explicit_uri(role)
        if explicit:
            if ":/" not in explicit:
                require_pulled(explicit)  # a pulled folder: checked before any data is made
            out[role] = explicit
            continue
        name = spec.registered_name(ROLE_COMPONENT[role])
        have = aliases(spec.store, name)
        want = spec.wants_finetuned and role in FINETUNED_ROLES and not (role == "skills" and not spec.finetune_skills)
        alias = ft if want and ft in have else src
        got_ft |= alias == ft and want
        if alias not in have:
            raise UserError(f"{name} has no version @{alias} (for {role}): run `lit-switch pretrain` "
                            "first, or see `lit-switch models list`")
        out[role] = f"models:/{name}/{have[alias]}"
    needs_ft = [r for r in out if r in FINETUNED_ROLES and not spec.explicit_uri(r)
                and not (r == "skills" and not spec.finetune_skills)]
    if spec.wants_finetuned and needs_ft and not got_ft:
        raise UserError(f"no model is registered as @{ft}: run `lit-switch finetune task={spec.task_name} "
                        f"demos={spec.demos}` first, or evaluate the pretrained versions with demos=0")
    return out


def load_models(store: Store, uris: dict[str, str], state_view: str) -> dict[str, torch.nn.Module]:
    """Load each role's module (frozen, eval mode), refusing a version of the wrong component or
    of another state view than ``state_view`` (``data.state_view``).

    A value without ``:/`` is a pulled folder: its weights-only form is loaded (``load_pulled``).
    """
    cache: dict[str, torch.nn.Module] = {}
    out = {}
    for role, uri in uris.items():
        if uri not in cache:
            local = ":/" not in uri
            cache[uri] = load_pulled(uri, ROLE_COMPONENT[role]) if local else load_version(uri, store)
        m = cache[uri]
        want = CLASS_OF[ROLE_COMPONENT[role]]
        if type(m).__name__ != want:
            raise UserError(f"{uri} is a {type(m).__name__}, not a {want} ({role}): point evaluate.models.{role} at a "
                            f"{ROLE_COMPONENT[role]} version")
        out[role] = m
    views = {str(m.hparams.state_view) for m in out.values()}
    if len(views) > 1:
        raise UserError(f"the models were trained on different state views {sorted(views)}: use versions of one data.state_view")
    for role, m in out.items():
        check_view(m, uris[role], state_view)
    return out


def check_view(module: torch.nn.Module, uri: str, want: str) -> None:
    """UserError when ``module`` was trained on another state view than ``want`` (``data.state_view``)."""
    have = str(module.hparams.state_view)
    if have != want:
        raise UserError(f"{uri} was trained on data.state_view={have}, but this run sets data.state_view={want}: "
                        f"drop the override, or pretrain (and fine-tune) with data.state_view={want}")


def offline_windows(trajs, horizon: int, n: int, seed: int, view: str) -> tuple[torch.Tensor, torch.Tensor]:
    """``n`` seeded skill windows (n, H, d), (n, H, a) of the offline data (auto alpha)."""
    from lit_switch.data import samplers as S
    from lit_switch.data.datamodule import FlatBuffer

    buf = FlatBuffer.build(trajs, view)
    s_rows, a_rows = S.skill_windows(buf.table, horizon, n, np.random.default_rng([seed, 0xA1]))
    return buf.states[torch.from_numpy(s_rows)][:, :horizon], buf.actions[torch.from_numpy(a_rows)]


def is_finetuned(store: Store, uri: str) -> bool:
    """Whether a ``models:/<name>/<version>`` version (or a pulled folder) was fine-tuned (has a ``finetuned_from`` tag)."""
    if ":/" not in uri:
        return "finetuned_from" in pulled_info(uri).get("tags", {})
    name, _, ver = uri[len("models:/"):].partition("/")
    if not uri.startswith("models:/") or not ver.isdigit():
        return False
    return "finetuned_from" in client(store).get_model_version(name, ver).tags


def scan_alphas(store: Store, settings: AgentSettings, models: dict, uris: dict, agents, offline,
                demo_windows) -> dict[str, dict]:
    """Per VAE-switch agent: {'fixed', 'auto', 'used', 'mode', 'calibrated_on'} alpha.

    Auto: ``switch.auto_scale`` x the scanning VAE's mean error on its own training windows:
    the demo's windows (``demo_windows(H)``) for a fine-tuned version, seeded offline windows
    (``offline(H)``) for a pretrained one, H being the scanning VAE's horizon.
    """
    mode = settings.alpha_mode
    out = {}
    for names, role, fixed in ((("switch_vae", "switch_vae_stall"), "scan_vae", settings.alpha_vae),
                               (("switch_oldvae",), "scan_oldvae", settings.alpha_oldvae)):
        names = [n for n in names if n in agents]  # the stall variant scans as switch_vae does
        if not names:
            continue
        where = "demo" if is_finetuned(store, uris[role]) else "offline"
        H = int(models[role].hparams.horizon)  # the scan's own window length
        ws, wa = demo_windows(H) if where == "demo" else offline(H)
        auto = calibrate_alpha(models[role], ws, wa, settings.auto_scale)
        for name in names:
            out[name] = {"fixed": fixed, "auto": auto, "used": auto if mode == "auto" else fixed, "mode": mode,
                         "calibrated_on": where}
    return out


def assemble(spec: EvaluationSpec, uris: dict[str, str], demo: Trajectory,
             offline: list[Trajectory]) -> tuple[dict, dict, str]:
    """(role -> module, agent -> alpha dict, state view) of the versions ``uris`` for ``spec.agents``:
    the evaluation's and the probe's models, the switches' alphas calibrated on ``demo`` or on
    ``offline`` (``scan_alphas``)."""
    models = load_models(spec.store, uris, spec.state_view)
    view = next((str(m.hparams.state_view) for m in models.values()), spec.state_view)

    @functools.cache  # both VAE scans may calibrate on the same offline windows
    def offline_of(H: int):
        return offline_windows(offline, H, spec.agent.auto_windows, spec.seed, view)

    def demo_of(H: int):
        s = torch.as_tensor(state_view(demo.observations, view, has_velocities=demo.has_velocities))
        ws, wa, _ = windows(s, torch.as_tensor(demo.actions), H)
        if len(ws) == 0:
            raise UserError(f"the demo has {len(demo)} steps, fewer than the skill horizon {H}: give a longer demo")
        return ws, wa

    return models, scan_alphas(spec.store, spec.agent, models, uris, spec.agents, offline_of, demo_of), view
