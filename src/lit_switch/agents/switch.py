"""Switch (paper Sec. 2.4, Algorithm 2): skills where they apply, GCBC elsewhere.

Each step: subgoal g by FIST's retrieval; ``is_skill_effective`` decides, per env,
- ``cls`` (Sec. 2.4.1): f(s, g) >= ``threshold`` with the effectiveness classifier;
- ``vae`` / ``oldvae`` (Sec. 2.4.2): the label from the offline scan of the demo (Algorithm 3)
  with the fine-tuned (vae) or the pretrained (oldvae) skill VAE and threshold alpha, read at
  the terminal state i* + H - 1 of the window that starts at the nearest demo state i*: the
  window of the skill about to run towards the subgoal (the paper's subgoal is that terminal
  state, s_{t+H-1}; ours is H steps ahead as in FIST, so reading the label at the subgoal would
  judge the window one step later). Past the last window (i* > T - H) the last label holds;
then acts with the skill policy (q_psi + decoder) or with pi_GCBC(a | s, g). The trace's score
is the classifier output, or the scan's reconstruction error of the window starting at i*.

Two variants beyond the paper's (its first direction for future work, better switching):
``hysteresis`` h (cls): the skills take over when f >= threshold + h and hand back when
f < threshold - h, so a score hovering at the threshold does not flip the policy each step;
``dwell`` D: after a change of policy an env keeps it for at least D steps (a skill, once
chosen, runs for about its horizon, as FIST's skills do). Both default to 0: the paper's rule.
``stall`` N (any rule, ``switch.stall``; 0: off, the paper's): where the retrieved demo index has
not passed its furthest for N steps (the chain report's stall), the other policy acts for the
next H steps, then the rule decides again; a rule suggested by where the chains break.
``rel`` (``switch_rel``): the label of the relative scan (``agents.scan.relative_scan``), read as
the VAE's: the skills where, on the demo's window, they reproduce its actions better than GCBC.
"""

from __future__ import annotations

import numpy as np
import torch

from lit_switch.agents.base import Agent, Step
from lit_switch.agents.retrieval import GoalRetriever
from lit_switch.agents.scan import relative_scan, scan_demo
from lit_switch.agents.skills import SkillPolicy

MODES = ("cls", "vae", "rel")


def sticky(use: np.ndarray, score: np.ndarray, current: np.ndarray, held: np.ndarray, threshold: float,
           hysteresis: float, dwell: int) -> tuple[np.ndarray, np.ndarray]:
    """One step of the policy choice, per env (arrays (N,)): ``use`` the rule's choice (True: skills),
    ``score`` its classifier output, ``current`` the policy acting so far, ``held`` the steps since
    its last change. Returns (the policy that acts now, the new ``held``). With hysteresis the
    skills need score >= threshold + h to take over and score < threshold - h to hand back; a
    change waits until the current policy has acted ``dwell`` steps."""
    want = use
    if hysteresis > 0:
        want = np.where(current, score >= threshold - hysteresis, score >= threshold + hysteresis)
    new = np.where((want != current) & (held + 1 >= dwell), want, current)
    return new, np.where(new != current, 0, held + 1)


class SwitchAgent(Agent):
    """Args:
        name: switch_cls | switch_vae | switch_oldvae | a variant. mode: 'cls', 'vae' or 'rel' (the
            relative scan, ``agents.scan.relative_scan``: the acting policies themselves on the demo).
        skill_vae: the VAE whose q_psi and decoder act. gcbc: the goal-conditioned policy.
        retriever_args: GoalRetriever keywords (horizon, metric, distance, normalizer).
        classifier: f(s, g) (mode cls). threshold: its cut (0.5).
        scan_vae: the VAE that scans the demo (mode vae). alpha: the scan's threshold.
        replan_every, sample_z: as FIST.
        hysteresis: the band around the threshold (mode cls) inside which the policy stays as it is.
        dwell: the fewest steps a policy holds after a change.
        stall: steps without progress along the demo after which the other policy takes over for H steps (0: never).
    """

    def __init__(self, name: str, mode: str, skill_vae, gcbc, retriever_args: dict, *, classifier=None,
                 threshold: float = 0.5, scan_vae=None, alpha: float | None = None,
                 replan_every: int = 2, sample_z: bool = True, hysteresis: float = 0.0, dwell: int = 0,
                 stall: int = 0):
        if mode not in MODES:
            raise ValueError(f"switch mode {mode!r}: use one of {MODES}")
        if mode == "cls" and classifier is None:
            raise ValueError(f"{name}: mode cls needs a classifier")
        if mode == "vae" and (scan_vae is None or alpha is None):
            raise ValueError(f"{name}: mode vae needs scan_vae and alpha")
        if hysteresis < 0 or dwell < 0 or (hysteresis > 0 and mode != "cls"):
            raise ValueError(f"{name}: hysteresis >= 0 (mode cls only) and dwell >= 0, got {hysteresis}, {dwell}")
        if stall < 0:
            raise ValueError(f"{name}: stall >= 0 (0: off), got {stall}")
        super().__init__(name, gcbc.hparams.state_view)
        self.mode = mode
        self.gcbc = gcbc
        self.skills = SkillPolicy(skill_vae, replan_every, sample_z)
        self.retriever_args = retriever_args
        self.classifier = classifier
        self.threshold = float(threshold)
        self.scan_vae = scan_vae
        self.alpha = None if alpha is None else float(alpha)
        self.hysteresis, self.dwell, self.stall = float(hysteresis), int(dwell), int(stall)
        self.horizon = int((scan_vae or skill_vae).hparams.horizon)  # the scans' window length

    def _reset(self, seeds: list[int]) -> None:
        self.current: np.ndarray | None = None  # per env: the policy acting (True: skills), None before the first step
        self.held = np.zeros(len(seeds), dtype=int)  # per env: steps since its last change of policy
        n = len(seeds)
        self.furthest = np.full(n, -1)          # per env (stall): the furthest retrieved index so far
        self.since = np.zeros(n, dtype=int)     # steps since it last grew
        self.handover = np.zeros(n, dtype=int)  # steps the other policy still acts
        self.retriever = GoalRetriever(self.demo_states, **self.retriever_args)
        self.skills.reset(seeds)
        if self.mode == "vae":
            self.labels, self.errors = scan_demo(self.scan_vae, self.demo_states, self.demo_actions, self.alpha)
        elif self.mode == "rel":
            self.labels, self.errors = relative_scan(self.skills.vae, self.gcbc, self.demo_states, self.demo_actions)

    def decide(self, states: torch.Tensor, idx: torch.Tensor, goal_idx: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
        """is_skill_effective per env: (use_skill (N,) bool, score (N,) float)."""
        if self.mode == "cls":
            score = self.classifier.score(states, self.demo_states[goal_idx]).double().numpy()
            return score >= self.threshold, score
        H = self.horizon
        last = max(H - 1, len(self.demo_actions) - 1)
        end = np.minimum(idx.numpy() + H - 1, last)
        return self.labels[end], self.errors[end]

    def stick(self, use: np.ndarray, score: np.ndarray) -> np.ndarray:
        """The rule's choice ``use`` (N,) with hysteresis and dwell applied: the policy that acts."""
        if self.current is None:
            self.current = use.copy()
            return use
        self.current, self.held = sticky(use, score, self.current, self.held, self.threshold, self.hysteresis,
                                         self.dwell)
        return self.current

    def hand_over(self, use: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """``use`` with the stall rule applied (per env): after ``stall`` steps in which the retrieved
        index has not passed its furthest, the other policy acts for the next H steps."""
        grew = idx > self.furthest
        self.furthest = np.maximum(self.furthest, idx)
        self.since = np.where(grew, 0, self.since + 1)
        start = (self.since >= self.stall) & (self.handover == 0)
        self.handover = np.where(start, self.horizon, np.maximum(self.handover - 1, 0))
        self.since = np.where(start, 0, self.since)
        return np.where(self.handover > 0, ~use, use)

    def _act(self, states: torch.Tensor) -> Step:
        idx, goal = self.retriever.lookup(states)
        use, score = self.decide(states, idx, goal)
        use = self.stick(use, score)
        if self.stall:
            use = self.hand_over(use, idx.numpy())
        goals = self.demo_states[goal]
        actions = torch.zeros(len(states), self.demo_actions.shape[1])
        sk, gc = np.flatnonzero(use), np.flatnonzero(~use)
        if len(sk):
            actions[sk] = self.skills.act(states[sk], goals[sk], sk)
        if len(gc):
            actions[gc] = self.gcbc.act(states[gc], goals[gc])
        self.skills.pause(~use)
        policy = ["skill" if u else "gcbc" for u in use]
        return Step(actions, policy, score, idx.numpy(), goal.numpy())
