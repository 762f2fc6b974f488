"""One LightningDataModule over a trajectory list that serves each component its batches.

Everything heavy is done once in ``__init__``: the split by episode, the flat arrays (as
torch tensors), the window table, the normaliser. A batch is then a handful of numpy index
draws (``samplers``) and one tensor gather per field: no per-sample Python loop. The loaders
yield whole batches (``batch_size=None``) from an ``IterableDataset`` of
``batches_per_epoch`` batches, grouped into chunks of ``steps_per_call`` batches (one
Lightning training step runs one optimiser step per batch of a chunk: ``components.chunking``);
the validation loader replays the same ``val_batches`` batches every time, so ``val/*`` curves
are comparable across epochs.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader, IterableDataset, get_worker_info

from lit_switch.data import samplers as S
from lit_switch.data.normalization import MIN_STD, Normalizer
from lit_switch.data.trajectory import Trajectory, state_view
from lit_switch.errors import UserError
from lit_switch.kitchen.reset import N_ARM

COMPONENT_BATCHES = ("skill_vae", "distance", "gcbc", "bc", "classifier")
NOISY = ("gcbc", "bc")  # the components whose demo rows demo_noise perturbs (a state and its action label)


@dataclass
class FlatBuffer:
    """Episodes in the flat layout of ``samplers`` (states (N, d), actions (N, a) padded)."""

    states: torch.Tensor
    actions: torch.Tensor
    row_end: np.ndarray
    table: S.WindowTable
    n_episodes: int

    @classmethod
    def build(cls, trajectories: list[Trajectory], view: str) -> FlatBuffer:
        states = [state_view(t.observations, view, has_velocities=t.has_velocities).astype(np.float32) for t in trajectories]
        actions = [t.actions.astype(np.float32) for t in trajectories]
        flat_s, flat_a, lengths = S.concat_episodes(states, actions)
        row_end = S.row_ends(lengths)
        return cls(torch.from_numpy(flat_s), torch.from_numpy(flat_a), row_end, S.window_table(row_end), len(trajectories))

    @property
    def n_rows(self) -> int:
        return len(self.states)


class _BatchStream(IterableDataset):
    """n_batches batches from make_batch(rng) per pass; pass e seeded by (seed, rank, worker, e).

    ``chunk`` > 1 yields lists of up to ``chunk`` consecutive batches (the last one of a pass
    shorter if ``chunk`` does not divide n_batches), drawn from the same generator in the same
    order as one by one; ``chunk`` = 1 yields the batches themselves.

    Training streams number their passes from ``first_pass`` (the trainer's epoch when the
    loader is built, so a resumed run draws the batches of the epoch it resumes at); every DDP
    rank and loader worker gets its own stream. Validation streams (``replay``) draw the same
    batches every pass.
    """

    def __init__(self, make_batch: Callable[[np.random.Generator], dict], n_batches: int, seed: int, replay: bool,
                 first_pass: int = 0, chunk: int = 1):
        self.make_batch = make_batch
        self.n_batches = n_batches
        self.chunk = chunk
        self.seed = seed
        self.replay = replay
        self.next_pass = first_pass

    def __len__(self) -> int:
        return -(-self.n_batches // self.chunk)  # items (batches or chunks) per pass

    def __iter__(self) -> Iterator[dict | list[dict]]:
        info = get_worker_info()
        worker = 0 if info is None else info.id
        items = range(len(self)) if info is None else range(worker, len(self), info.num_workers)
        rank = torch.distributed.get_rank() if torch.distributed.is_available() and torch.distributed.is_initialized() else 0
        epoch = 0 if self.replay else self.next_pass
        self.next_pass += 1  # in the worker process with persistent workers, else in this one
        rng = np.random.default_rng([self.seed, rank, worker, epoch])
        for i in items:
            if self.chunk == 1:
                yield self.make_batch(rng)
            else:
                yield [self.make_batch(rng) for _ in range(min(self.chunk, self.n_batches - i * self.chunk))]


def _rows(table: np.ndarray, rows: np.ndarray) -> torch.Tensor:
    """``table[rows]`` (rows of any shape) as a new tensor."""
    return torch.from_numpy(table[rows])


class KitchenDataModule(L.LightningDataModule):
    """Batches of one component from a list of trajectories.

    Args:
        trajectories: the offline data (any reader's ``Trajectory`` list).
        component: which batches to serve: skill_vae | distance | gcbc | bc | classifier.
        batch_size: rows per batch (the demo rows included).
        seed: fixes the split and every batch.
        state_view: 'positions' (30-d) or 'full' (59-d), see ``trajectory.state_view``.
        val_fraction: share of episodes held out for validation (split by episode).
        horizon: H of the skill windows and of the distance positives (k <= H).
        gcbc_horizon: [H_min, H_max] of GCBC windows (Algorithm 1; Table 7: [5, 20]).
        classifier_horizon: [H_min, H_max] of classifier windows (Algorithm 5; [5, 15]).
        demos: target demonstrations mixed into every training batch (fine-tuning), or None.
        demo_share: share of each training batch from ``demos`` (paper C.2: 0.02 for GCBC);
            validation batches stay offline-only.
        demo_noise: sigma (rad) of Gaussian noise on the arm joints of the demo rows' states
            (gcbc, bc), their goals and actions kept: noise injection on the demo (not the paper's; 0: off).
        batches_per_epoch: length of a training epoch, in batches (= optimiser steps).
        steps_per_call: batches per Lightning training step (a chunk; ``components.chunking``);
            recorded in checkpoints, and a resume with another value is refused.
        val_batches: validation batches (the same ones every epoch).
        num_workers: DataLoader worker processes (0: batches built in the training process,
            which is fast enough: see bench/training_throughput.py).
        fake_states: sigma(s) of the classifier: 'uniform' (per-dim box of the training
            states widened by fake_margin of its range) or 'gaussian' (data mean,
            (1 + fake_margin) * std).
        fake_margin: widening of sigma(s), see above.
        min_std: floor of the normaliser's std.

    Exposes ``normalizer`` (train-split statistics), ``state_dim``, ``action_dim``.
    """

    def __init__(
        self,
        trajectories: list[Trajectory],
        component: str,
        *,
        batch_size: int,
        seed: int,
        state_view: str = "positions",
        val_fraction: float = 0.05,
        horizon: int = 10,
        gcbc_horizon: tuple[int, int] = (5, 20),
        classifier_horizon: tuple[int, int] = (5, 15),
        demos: list[Trajectory] | None = None,
        demo_share: float = 0.0,
        demo_noise: float = 0.0,
        batches_per_epoch: int = 1000,
        steps_per_call: int = 1,
        val_batches: int = 10,
        num_workers: int = 0,
        fake_states: str = "uniform",
        fake_margin: float = 0.1,
        min_std: float = MIN_STD,
    ):
        super().__init__()
        if component not in COMPONENT_BATCHES:
            raise UserError(f"unknown component {component!r}: use one of {', '.join(COMPONENT_BATCHES)}")
        if batch_size < 1 or batches_per_epoch < 1 or steps_per_call < 1:
            raise UserError(f"batch_size={batch_size}, batches_per_epoch={batches_per_epoch} and "
                            f"steps_per_call={steps_per_call} must be >= 1")
        if not trajectories:
            raise UserError("no trajectories for the datamodule: check the dataset path and the task filter")
        if fake_states not in S.FAKE_DISTRIBUTIONS:
            raise UserError(f"unknown fake-state distribution {fake_states!r}: use one of {', '.join(S.FAKE_DISTRIBUTIONS)}")
        for name, (lo, hi) in (("gcbc_horizon", gcbc_horizon), ("classifier_horizon", classifier_horizon)):
            if not 1 <= lo <= hi:
                raise UserError(f"{name}=[{lo}, {hi}] must satisfy 1 <= H_min <= H_max")
        if horizon < 1:
            raise UserError(f"horizon={horizon} must be >= 1")
        self.component = component
        self.batch_size = batch_size
        self.seed = seed
        self.view = state_view
        self.horizon = horizon
        self.gcbc_horizon = (int(gcbc_horizon[0]), int(gcbc_horizon[1]))
        self.classifier_horizon = (int(classifier_horizon[0]), int(classifier_horizon[1]))
        self.batches_per_epoch = batches_per_epoch
        self.steps_per_call = steps_per_call
        self.val_batches = val_batches
        self.num_workers = num_workers
        self.fake_distribution = fake_states

        train_ids, val_ids = S.split_episodes(len(trajectories), val_fraction, seed)
        self.train_ids, self.val_ids = train_ids, val_ids
        self.train = FlatBuffer.build([trajectories[i] for i in train_ids], state_view)
        self.val = FlatBuffer.build([trajectories[i] for i in val_ids], state_view) if len(val_ids) else None
        self.demos = FlatBuffer.build(demos, state_view) if demos else None
        self.n_demo = S.demo_count(batch_size, demo_share)
        if not demo_noise >= 0.0:
            raise UserError(f"demo_noise={demo_noise}: give a sigma >= 0 in rad (0: off)")
        if demo_noise and component not in NOISY:
            raise UserError(f"demo_noise={demo_noise} applies to {' and '.join(NOISY)} only, not {component}: set it to 0")
        self.demo_noise = float(demo_noise)
        if self.n_demo and self.demos is None:
            raise UserError(f"demo_share={demo_share} needs target demos: pass demos= or set demo_share=0")
        for buf, what in ((self.train, "train"), (self.val, "validation"), (self.demos, "demo")):
            if buf is not None:
                S.require_windows(buf.table, self._min_actions(), f"{component} {what} windows")

        self.normalizer = Normalizer.fit(self.train.states.numpy(), min_std=min_std)
        self.fake_params = S.fake_state_params(self.train.states.numpy(), fake_states, fake_margin)
        self.state_dim = int(self.train.states.shape[1])
        self.action_dim = int(self.train.actions.shape[1])

    def _min_actions(self) -> int:
        """Actions a window of this component needs (the longest horizon it draws)."""
        return {
            "skill_vae": self.horizon,
            "distance": 1,
            "gcbc": self.gcbc_horizon[1],
            "classifier": self.classifier_horizon[1],
            "bc": 1,
        }[self.component]

    # --- batches ------------------------------------------------------------------------

    def sample(self, buf: FlatBuffer, n: int, rng: np.random.Generator) -> dict[str, torch.Tensor]:
        """One batch of n rows of this component from one buffer (see ``data.batches``).

        Rows are gathered in numpy (``_rows``): the values torch indexing gives, at about a third
        of its fixed cost per call, which is most of a small batch's cost (the sampler runs
        inside every training step).
        """
        c = self.component
        states, actions = buf.states.numpy(), buf.actions.numpy()
        if c == "skill_vae":
            s_rows, a_rows = S.skill_windows(buf.table, self.horizon, n, rng)
            return {"states": _rows(states, s_rows), "actions": _rows(actions, a_rows)}
        if c == "distance":
            a, p = S.contrastive_pairs(buf.table, buf.row_end, self.horizon, n, rng)
            return {"anchor": _rows(states, a), "positive": _rows(states, p)}
        if c == "gcbc":
            t, g = S.relabel_windows(buf.table, self.gcbc_horizon, n, rng)
            return {"state": _rows(states, t), "goal": _rows(states, g), "action": _rows(actions, t)}
        if c == "bc":
            t = S.bc_pairs(buf.table, n, rng)
            return {"state": _rows(states, t), "action": _rows(actions, t)}
        ix = S.classifier_batch(buf.table, self.classifier_horizon, n, buf.n_rows, rng)
        state, goal = states[ix.state], states[ix.goal]
        n_fs = int(ix.fake_state.sum())
        fakes = S.fake_states(self.fake_params, self.fake_distribution, n_fs + int(ix.fake_goal.sum()), rng)
        state[ix.fake_state] = fakes[:n_fs]
        goal[ix.fake_goal] = fakes[n_fs:]
        return {"state": torch.from_numpy(state), "goal": torch.from_numpy(goal),
                "label": torch.from_numpy(ix.label), "kind": torch.from_numpy(ix.kind)}

    def train_batch(self, rng: np.random.Generator) -> dict[str, torch.Tensor]:
        """A training batch: batch_size - n_demo offline rows, then n_demo demo rows."""
        batch = self.sample(self.train, self.batch_size - self.n_demo, rng)
        if self.n_demo:
            demo = self.sample(self.demos, self.n_demo, rng)
            if self.demo_noise:
                arm = demo["state"][:, :N_ARM]
                arm += torch.from_numpy(rng.normal(0.0, self.demo_noise, arm.shape).astype(np.float32))
            batch = {k: torch.cat([batch[k], demo[k]]) for k in batch}
        return batch

    def val_batch(self, rng: np.random.Generator) -> dict[str, torch.Tensor]:
        return self.sample(self.val, self.batch_size, rng)

    # --- Lightning hooks ----------------------------------------------------------------

    def _loader(self, stream: _BatchStream) -> DataLoader:
        return DataLoader(stream, batch_size=None, num_workers=self.num_workers, persistent_workers=self.num_workers > 0)

    def train_dataloader(self) -> DataLoader:
        trainer = getattr(self, "trainer", None)
        first = trainer.current_epoch if trainer is not None else 0
        return self._loader(_BatchStream(self.train_batch, self.batches_per_epoch, self.seed, replay=False, first_pass=first,
                                         chunk=self.steps_per_call))

    def val_dataloader(self) -> DataLoader | list:
        if self.val is None or self.val_batches == 0:
            return []
        return self._loader(_BatchStream(self.val_batch, self.val_batches, self.seed + 1, replay=True))

    def state_dict(self) -> dict:
        """Saved in every checkpoint: Lightning's batch counters there count chunks of this size."""
        return {"steps_per_call": self.steps_per_call}

    def load_state_dict(self, state: dict) -> None:
        """Refuse to resume a checkpoint written with another chunk size (its batch counters would be misread)."""
        k = int(state.get("steps_per_call", 1))
        if k != self.steps_per_call:
            raise UserError(f"the checkpoint was written with {k} optimiser steps per training step, this run uses "
                            f"{self.steps_per_call}: resume with the settings of the interrupted run "
                            "(trainer.steps_per_call, log_every_n_steps, checkpoint_every_n_steps, batches_per_epoch)")
