"""How the scripted expert acts and what a recording keeps: the knobs a dataset is made with.

- ``noise``: std of the AR(1) noise on the 7 arm entries of every action the env executes.
- ``labels``: the action stored at each visited state. ``executed`` is what the env received
  (noise included: what a recording of a teleoperator gives); ``intended`` is the expert's own
  action before the noise (DART, Laskey et al. 2017): the states come from the noisy run, the
  label is the correction the expert meant to make there, so a cloned policy learns to come
  back to the path instead of copying the noise. With AR(1) noise an executed label also
  carries the noise that pushed the state off the path (E[noise_t | s_t] != 0 when the noise is
  correlated), which teaches a cloned policy to drift further.
- ``grasp``: when the gripper closes. ``visible`` closes while the hand moves in, once it is
  within ``CLOSE_WITHIN`` of the grasp point, and holds one step: the close is a function of the
  state (hand-to-handle distance, fingers), so a Markov policy can reproduce it. ``timer``
  is the earlier expert: the approach converges to a few mm, then two or three steps of
  "close" at a standstill (the kettle: three), which a policy of the state cannot tell from the
  "open" steps just before them (it stalls at the handle).
- ``world``: ``human`` records with ``kitchen.expert.human.Demonstrator`` (a person's tempo,
  route modes, pauses, overshoots and regrasps); ``default`` is the plain expert.
- ``push``: when the light-switch and slide-cabinet plans (made with closed fingers) close them.
  ``approach`` closes on the way into the pre-point, once the hand is within
  ``plans.PUSH_CLOSE_WITHIN`` of it, and opens them on the retreat: inside the subtask's crop,
  a function of the state. ``transit`` is the expert before the unseen-orders work: it closes
  at the start of the transit (outside every crop, so no cloned policy learns it) and keeps
  them closed into the next transit (docs/notes/closed-loop.md section 7).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from lit_switch.errors import UserError

LABELS = ("executed", "intended")
GRASPS = ("visible", "timer")
PUSHES = ("approach", "transit")
WORLDS = ("default", "human")


@dataclass(frozen=True)
class Style:
    noise: float = 0.05
    labels: str = "executed"
    grasp: str = "visible"
    push: str = "approach"
    world: str = "default"  # human: the demonstrator of kitchen/expert/human.py draws timing and routes
    world_version: int | None = None  # the human world's version (kitchen.expert.human.VERSIONS); None: the current

    def __post_init__(self):
        if not 0.0 <= float(self.noise) <= 0.5:
            raise UserError(f"expert noise={self.noise}: use a std in [0, 0.5] (action units; 0.05 is the recipe's)")
        if self.labels not in LABELS:
            raise UserError(f"expert labels={self.labels!r}: use one of {', '.join(LABELS)}")
        if self.grasp not in GRASPS:
            raise UserError(f"expert grasp={self.grasp!r}: use one of {', '.join(GRASPS)}")
        if self.push not in PUSHES:
            raise UserError(f"expert push={self.push!r}: use one of {', '.join(PUSHES)}")
        if self.world not in WORLDS:
            raise UserError(f"data.world={self.world!r}: use one of {', '.join(WORLDS)}")
        if self.world == "human":
            from lit_switch.kitchen.expert.human import CURRENT, VERSIONS

            if self.world_version is None:
                object.__setattr__(self, "world_version", CURRENT)
            if self.world_version not in VERSIONS:
                raise UserError(f"data.world_version={self.world_version}: the human world has version(s) "
                                f"{', '.join(map(str, VERSIONS))}")

    def to_dict(self) -> dict:
        """The fields; ``world`` only when not the default (a default-world spec keeps its fingerprint)."""
        d = asdict(self)
        if d["world"] == "default":
            del d["world"], d["world_version"]
        return d


TIMER = Style(noise=0.05, labels="executed", grasp="timer", push="transit")  # the expert before the closed-loop issue
