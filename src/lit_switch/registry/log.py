"""Log a trained component into its run and register it as a new version with an alias.

The artifact is the pickled LightningModule (config, weights and normalisation buffers in one
object; style note 5): MLflow 3.18's default "pt2" serialisation keeps only ``forward`` and so
loses ``encode`` / ``act`` / ``score``, hence ``serialization_format="pickle"``. Passing
``pip_requirements`` skips MLflow's requirement inference (6-11 s per model). A module with a
non-finite parameter or buffer (a diverged fit) is refused before anything is logged.
"""

from __future__ import annotations

import copy
import hashlib
import logging
import subprocess
from importlib.metadata import PackageNotFoundError, version

import torch
from omegaconf import DictConfig

from lit_switch.config import project_root
from lit_switch.errors import UserError
from lit_switch.registry.store import client, ensure_store
from lit_switch.signals import release_unwound

MODEL_ARTIFACT = "model"
REGISTERED_TAG = "lit_switch.registered_version"  # run tag: the version this run became


def registered_name(cfg: DictConfig, component: str) -> str:
    """The registered model of a component, e.g. ``lit-switch-gcbc``."""
    return f"{cfg.registry.prefix}{component}"


def git_commit() -> str | None:
    """The project's HEAD commit, None outside a git checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=project_root(), capture_output=True,
                             text=True, timeout=5, check=True)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def pip_requirements() -> list[str]:
    """What a fresh Python needs to unpickle the model: lit-switch and its stack, pinned."""
    reqs = []
    for pkg in ("lit-switch", "torch", "lightning", "mlflow", "numpy"):
        try:
            reqs.append(f"{pkg}=={version(pkg)}")
        except PackageNotFoundError:
            reqs.append(pkg)
    return reqs


def weights_digest(module: torch.nn.Module) -> str:
    """16 hex digits of SHA-256 over the module's state (names, dtypes, shapes, bytes): two versions
    with the same digest hold bit-identical weights and buffers, which is how two machines' runs of
    one seed are compared (a seed fixes a CPU run on one kind of CPU; tag ``torch_cpu``)."""
    h = hashlib.sha256()
    for name, t in sorted(module.state_dict().items()):
        t = t.detach().cpu()
        h.update(f"{name}|{t.dtype}|{tuple(t.shape)}|".encode())
        h.update(t.contiguous().reshape(-1).view(torch.uint8).numpy().tobytes())  # 0-d buffers too
    return h.hexdigest()[:16]


def first_non_finite(module: torch.nn.Module) -> str | None:
    """The name of the first parameter or floating-point buffer with a NaN / inf entry, else None."""
    tensors = [*module.named_parameters(), *module.named_buffers()]
    for name, t in tensors:
        if t.is_floating_point() and not bool(torch.isfinite(t.detach()).all()):
            return name
    return None


def check_finite(module: torch.nn.Module, component: str) -> None:
    """UserError naming ``component`` and the first non-finite tensor (nothing is logged then)."""
    bad = first_non_finite(module)
    if bad is not None:
        raise UserError(f"{component}: refusing to register a module with a non-finite tensor "
                        f"{bad!r} (a diverged fit): nothing logged; retrain it (docs/components.md)")


def log_and_register(cfg: DictConfig, module: torch.nn.Module, component: str, run_id: str,
                     tags: dict[str, str]) -> int:
    """Log ``module`` into run ``run_id``, register it, alias it ``cfg.registry.alias``; return the version.

    ``tags`` (dataset fingerprint/path/split/task, preset, seed, ...) go on the model version and
    the run, with the weights' digest and the CPU kernels torch chose (``torch_cpu``: AVX2, AVX512, ...); ``preset`` defaults to ``cfg.preset``, so every version says which preset it came from. Called only after a completed fit, so a failed run never leaves a version behind;
    a module with a non-finite parameter or buffer raises UserError before anything is logged.
    """
    check_finite(module, component)
    import mlflow
    import mlflow.pytorch

    logging.getLogger("mlflow.pytorch").setLevel(logging.ERROR)  # its pickle caution, on every log
    ensure_store(cfg)
    # a detached CPU copy: components offer export(); any other module is deep-copied
    model = module.export() if hasattr(module, "export") else copy.deepcopy(module).cpu().eval()
    name = registered_name(cfg, component)
    # the logged model lands in the *active* experiment: make it the run's, not "Default"
    mlflow.set_experiment(experiment_id=client(cfg).get_run(run_id).info.experiment_id)
    info = mlflow.pytorch.log_model(model, name=MODEL_ARTIFACT, run_id=run_id,
                                    registered_model_name=name, serialization_format="pickle",
                                    pip_requirements=pip_requirements(), await_registration_for=0)
    c = client(cfg)
    ver = int(info.registered_model_version)
    tags = {"preset": str(cfg.preset), **tags, "component": component, "run_id": run_id,  # models list shows it
            "weights_digest": weights_digest(model), "torch_cpu": torch.backends.cpu.get_cpu_capability()}
    commit = git_commit()
    if commit:
        tags["git_commit"] = commit
    try:
        for k, v in tags.items():
            c.set_model_version_tag(name, str(ver), k, str(v))
        c.set_registered_model_alias(name, cfg.registry.alias, str(ver))
        c.set_tag(run_id, REGISTERED_TAG, str(ver))
    except BaseException as e:
        release_unwound(e)
        c.delete_model_version(name, str(ver))  # no untagged, unaliased version left behind
        raise
    return ver
