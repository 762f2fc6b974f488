"""A world: the demonstrator, its data and the test streams, fixed together and fingerprinted.

``data.world`` names the world; the human world's parameters are ``kitchen.expert.human.VERSIONS``.
A world is fixed before any agent runs in it: a changed parameter is a new version, never an
edit (``tests/test_realism.py`` pins each version's fingerprint). The manifest of every generated
dataset records ``world`` = {name, version, params, protocol, fingerprint}: the fingerprint covers
the demonstrator (its parameters, and its code through the spec's ``expert`` version), the dataset
spec and the seeds of the test protocol's demos and sequences
(``test_seed``, ``paper.heldout``), so a result names the exact world it was measured in.
"""

from __future__ import annotations

from lit_switch.data.store import fingerprint, read_manifest
from lit_switch.errors import UserError
from lit_switch.kitchen.expert.human import CURRENT, VERSIONS


def world_params(name: str, version: int | None = None) -> tuple[int, dict | None]:
    """(version, the demonstrator's parameters as a dict) of a world; the default world has none."""
    if name != "human":
        return 1, None
    v = CURRENT if version is None else int(version)
    return v, VERSIONS[v].to_dict()


def world_block(name: str, spec: dict, protocol: dict, version: int | None = None) -> dict:
    """The manifest's world record: what it is, and one fingerprint of all that fixes it."""
    version, params = world_params(name, version)
    body = {"name": name, "version": version, "params": params, "protocol": protocol, "spec": spec}
    return {"name": name, "version": version, "params": params, "protocol": protocol,
            "fingerprint": fingerprint(body)}


def check_fixed(folder, allow_draft: bool = False) -> None:
    """Refuse to train or evaluate in a human world that misses a realism criterion.

    The manifest's ``realism.checks`` (written at generation) say which criteria the world meets;
    a draft is refused unless ``allow_draft`` (``data.draft_world=true``). The default world and
    data from other tools are not checked: they make no claim to be human-like.
    """
    man = read_manifest(folder) or {}
    world = man.get("world") or {}
    if world.get("name") != "human" or allow_draft:
        return
    checks = (man.get("realism") or {}).get("checks")
    missed = sorted(k for k, ok in (checks or {}).items() if ok is False)
    where = f"{folder} holds the human world v{world.get('version')}"
    if checks is None:
        raise UserError(f"{where} and has no realism block (it was generated before the block existed): delete "
                        "the folder and generate it again, or set data.draft_world=true to run in it anyway")
    if missed:
        raise UserError(f"{where}, which misses {', '.join(missed)} of the realism criteria (docs/worlds.md): "
                        "no agent runs in a world before it is fixed; set data.draft_world=true to run in the "
                        "draft anyway")
