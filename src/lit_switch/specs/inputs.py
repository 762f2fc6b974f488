"""What a stage reads from disk: the offline dataset and the target demos (``stages.inputs``)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class DatasetSpec:
    """The dataset of a config: its folder (``out`` or ``<paths.data>/<preset>``), the split read
    (``dataset``; ``task`` for the ideal one), and what ``data generate`` needs to write it where
    it is missing: ``spec`` (``data.generation.dataset_spec``, what its fingerprint hashes), the
    processes (``workers``), the preset named in its manifest and its ``world``. ``rank``: this process's DDP rank
    (only rank 0 generates)."""

    folder: str
    split: str
    task: str | None
    preset: str
    seed: int
    spec: dict = field(compare=False, hash=False)
    workers: int = 1
    rank: int = 0
    world: dict | None = field(default=None, compare=False, hash=False)  # data.worlds.world_block, for the manifest
    draft_world: bool = False  # data.draft_world: run in a human world that misses a realism criterion


@dataclass(frozen=True)
class InputsSpec:
    """The dataset and the target demos: ``demos`` of the protocol's (``demo_index`` on, or the
    file ``demo_path``), recorded with ``seed``, the reset's ``arm_std`` and ``max_steps``."""

    dataset: DatasetSpec
    task_name: str
    tasks: tuple[str, ...]
    demos: int
    demo_path: str | None
    seed: int
    arm_std: float
    max_steps: int
    demo_index: int
    protocol: str
    test_seed: int
