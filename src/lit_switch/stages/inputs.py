"""What the stages read from disk: the offline dataset (generated where missing) and the target demos.

``read_inputs`` is what the evaluation, the probe and the fine-tuning read, once, at the top of
the stage: the offline trajectories (the auto alpha's windows, the fine-tuning's offline share),
the target demos and the fingerprint of those a run uses. The dataset's tags (``dataset_tags``)
are read only by the stages that record them (pretraining, fine-tuning).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from lit_switch.data.store import MANIFEST, dataset_fingerprint, load_split
from lit_switch.data.targets import demo_fingerprint, target_demos
from lit_switch.data.trajectory import Trajectory
from lit_switch.data.worlds import check_fixed
from lit_switch.errors import UserError
from lit_switch.specs.inputs import DatasetSpec, InputsSpec


@dataclass(frozen=True)
class Inputs:
    """``folder``: the dataset's folder; ``offline``: its split; ``demos``: the target demos (at least
    one: the agents' reference demo is the first, also with ``demos=0``); ``demo_fingerprint``: the
    fingerprint of the first ``demos`` of them, the ones a run uses ("" with ``demos=0``)."""

    folder: Path
    offline: list[Trajectory]
    demos: list[Trajectory]
    demo_fingerprint: str


def write_dataset(dataset: DatasetSpec, recorder=None) -> Path:
    """Write the dataset ``dataset`` names (play, subtask_local, ideal-*, targets-*); return its folder."""
    from lit_switch.data.generation import generate_dataset

    out, made = generate_dataset(Path(dataset.folder), dataset.spec, workers=dataset.workers, preset=dataset.preset,
                                 recorder=recorder, world=dataset.world)
    if made:
        print(f"wrote {out} (MINARI_DATASETS_PATH={out}; `lit-switch data stats {out}`)")
    else:
        print(f"{out} already holds the dataset of this config: nothing to do", file=sys.stderr)
    return out


def key_tags(dataset: DatasetSpec, folder: Path) -> dict[str, str]:
    """The dataset tags a pretraining's ``run_key`` reads (split, task, fingerprint), without loading the data."""
    return {"dataset_split": dataset.split, "task": str(dataset.task if dataset.split == "ideal" else None),
            "dataset_fingerprint": dataset_fingerprint(folder)}


def written(dataset: DatasetSpec) -> bool:
    """Whether the dataset's folder holds a manifest (or ``out=`` names a D4RL / Minari file)."""
    folder = Path(dataset.folder)
    return (folder / MANIFEST).is_file() or folder.is_file()


def read_offline(dataset: DatasetSpec) -> tuple[Path, list[Trajectory]]:
    """(the dataset's folder, its split): generated where missing (by rank 0 alone), its world
    checked, then the split ``dataset`` names (``task``'s for the ideal one) read.

    An existing folder with a manifest (or an ``out=`` D4RL / Minari file) is used as it is.
    """
    folder = Path(dataset.folder)
    if not written(dataset):
        if dataset.rank != 0:
            raise UserError(f"rank {dataset.rank} finds no dataset at {folder}: generate it before a multi-node run")
        print(f"no dataset at {folder}: generating it (preset {dataset.preset})")
        folder = write_dataset(dataset)
    check_fixed(folder, dataset.draft_world)
    return folder, load_split(folder, dataset.split, task=dataset.task if dataset.split == "ideal" else None)


def dataset_tags(dataset: DatasetSpec, folder: Path, episodes: int) -> dict[str, str]:
    """The tags a run trained on the dataset in ``folder`` (``episodes`` of its split) records: its
    fingerprint among them, so a version names the exact data it was trained on."""
    return {"dataset_path": str(folder), **key_tags(dataset, folder), "preset": dataset.preset,
            "seed": str(dataset.seed), "episodes": str(episodes)}


def load_dataset(dataset: DatasetSpec) -> tuple[list, dict[str, str]]:
    """Generate the dataset if missing, read the split; return (trajectories, dataset tags)."""
    folder, trajs = read_offline(dataset)
    return trajs, dataset_tags(dataset, folder, len(trajs))


def read_demos(spec: InputsSpec) -> list[Trajectory]:
    """The target demos (>= 1) without reading the offline data: the protocol's from ``demo_index`` on
    (``data.targets.target_demos``; the protocol and the index were checked with the spec)."""
    return target_demos(Path(spec.dataset.folder), spec.task_name, spec.tasks, max(1, spec.demos),
                        demo_path=spec.demo_path, seed=spec.seed, arm_std=spec.arm_std, max_steps=spec.max_steps,
                        first=spec.demo_index, protocol=spec.protocol, test_seed=spec.test_seed)


def read_inputs(spec: InputsSpec) -> Inputs:
    """The offline data (generated where missing), the target demos and the used demos' fingerprint."""
    folder, offline = read_offline(spec.dataset)
    demos = read_demos(spec)
    return Inputs(folder, offline, demos, demo_fingerprint(demos[:spec.demos]) if spec.demos else "")
