"""The weights-only form of a component: plain tensors and numbers, rebuilt with the installed code.

A registered version is a pickled LightningModule: loading it runs whatever code the pickle
names, so it is for trusted stores only. ``weights.pt`` (written by ``lit-switch models pull``)
is a plain dict that ``torch.load(path, weights_only=True)`` reads without unpickling code:

    {"format": "lit-switch-weights", "format_version": 1,
     "component": "gcbc", "class": "GCBC",
     "hparams": {...},            # the constructor's arguments (save_hyperparameters)
     "state_dict": {...},         # every parameter and buffer, normaliser and BatchNorm included
     "normalizer": {"state_mean": tensor, "state_std": tensor}}   # also in state_dict; for readers

``from_weights`` builds the component's class from ``hparams`` and loads ``state_dict``
strictly: its outputs are bit-identical to the registered module's.
"""

from __future__ import annotations

from pathlib import Path

import torch

from lit_switch.errors import UserError

FORMAT = "lit-switch-weights"
FORMAT_VERSION = 1
WEIGHTS_FILE = "weights.pt"
_PLAIN = (str, int, float, bool, type(None))


def _plain(value, key: str):
    """``value`` as str / int / float / bool / None or a list of them (what weights_only loads)."""
    if isinstance(value, _PLAIN):
        return value
    if isinstance(value, (list, tuple)):
        return [_plain(v, key) for v in value]
    raise UserError(f"hyperparameter {key}={value!r} is not a plain value: it cannot go into {WEIGHTS_FILE}")


def component_name(module: torch.nn.Module) -> str:
    """The ``COMPONENTS`` key of ``module``'s class (UserError for anything else)."""
    from lit_switch.components import COMPONENTS

    for name, cls in COMPONENTS.items():
        if type(module) is cls:
            return name
    raise UserError(f"a {type(module).__name__} is not a lit-switch component "
                    f"({', '.join(COMPONENTS)}): it has no weights-only form")


def to_weights(module: torch.nn.Module) -> dict:
    """The weights-only dict of a component (tensors detached, on the CPU)."""
    name = component_name(module)
    state = {k: v.detach().cpu().clone() for k, v in module.state_dict().items()}
    return {"format": FORMAT, "format_version": FORMAT_VERSION, "component": name,
            "class": type(module).__name__,
            "hparams": {str(k): _plain(v, str(k)) for k, v in dict(module.hparams).items()},
            "state_dict": state,
            "normalizer": {"state_mean": state["state_mean"], "state_std": state["state_std"]}}


def from_weights(weights: dict, freeze: bool = True) -> torch.nn.Module:
    """The component of a weights-only dict, built by the installed code: CPU, eval mode,
    parameters frozen unless ``freeze=False``."""
    from lit_switch.components import COMPONENTS

    if not isinstance(weights, dict) or weights.get("format") != FORMAT:
        raise UserError(f"not a lit-switch {WEIGHTS_FILE} (no format {FORMAT!r}): pull the model again "
                        "with `lit-switch models pull`")
    if int(weights.get("format_version", 0)) > FORMAT_VERSION:
        raise UserError(f"{WEIGHTS_FILE} format {weights['format_version']} is newer than this lit-switch "
                        f"reads ({FORMAT_VERSION}): upgrade lit-switch")
    name = str(weights.get("component"))
    cls = COMPONENTS.get(name)
    if cls is None or cls.__name__ != weights.get("class"):
        raise UserError(f"{WEIGHTS_FILE} holds an unknown component {name!r}: use one of {', '.join(COMPONENTS)}")
    try:
        module = cls(**weights["hparams"])
        module.load_state_dict(weights["state_dict"], strict=True)
    except (TypeError, RuntimeError) as e:
        msg = str(e).strip().splitlines()[0]
        raise UserError(f"{WEIGHTS_FILE} does not fit the installed {cls.__name__} ({msg}): pull it again "
                        "with this lit-switch, or install the version it was pulled with") from None
    module.eval()
    if freeze:
        for p in module.parameters():
            p.requires_grad_(False)
    return module


def save_weights(module: torch.nn.Module, path: str | Path) -> dict:
    """Write ``to_weights(module)`` to ``path``; return the dict."""
    weights = to_weights(module)
    torch.save(weights, str(path))
    return weights


def read_weights(path: str | Path) -> dict:
    """``torch.load(path, weights_only=True)`` with a one-line UserError for a missing or corrupt file."""
    try:
        return torch.load(str(path), map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise UserError(f"no {path}: pull the model with `lit-switch models pull NAME@ALIAS --to DIR`") from None
    except Exception as e:  # noqa: BLE001 - torch raises many kinds for a bad file; all mean "not loadable"
        msg = str(e).strip().splitlines()[0][:200] if str(e).strip() else type(e).__name__
        raise UserError(f"cannot read {path} as weights only ({msg}): pull the model again") from None
