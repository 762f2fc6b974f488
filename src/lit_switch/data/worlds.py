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
from lit_switch.kitchen.expert.human import CURRENT, FIXED_MISSING, VERSIONS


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


def standing(folder) -> dict | None:
    """A generated human world's standing against the realism criteria: {name, version, missed,
    accepted} (``accepted``: the misses its version is fixed with, ``FIXED_MISSING``); None for the
    default world and data from other tools, which make no claim to be human-like. ``missed`` is None
    for a human world generated before the realism block existed."""
    man = read_manifest(folder) or {}
    world = man.get("world") or {}
    if world.get("name") != "human":
        return None
    checks = (man.get("realism") or {}).get("checks")
    missed = None if checks is None else sorted(k for k, ok in checks.items() if ok is False)
    version = world.get("version")
    return {"name": "human", "version": version, "missed": missed,
            "accepted": sorted(FIXED_MISSING.get(version, ()))}


def unaccepted(st: dict) -> list[str]:
    """The criteria a world of ``standing`` misses that its version is not fixed without (a draft's)."""
    return [k for k in st["missed"] or () if k not in st["accepted"]]


def check_fixed(folder, allow_draft: bool = False) -> None:
    """Refuse to train or evaluate in a human world that misses a realism criterion its version is
    not fixed without (a draft), unless ``allow_draft`` (``data.draft_world=true``).

    The manifest's ``realism.checks`` (written at generation) say which criteria the world meets.
    """
    st = standing(folder)
    if st is None or allow_draft:
        return
    where = f"{folder} holds the human world v{st['version']}"
    if st["missed"] is None:
        raise UserError(f"{where} and has no realism block (it was generated before the block existed): delete "
                        "the folder and generate it again, or set data.draft_world=true to run in it anyway")
    missed = unaccepted(st)
    if missed:
        raise UserError(f"{where}, which misses {', '.join(missed)} of the realism criteria (docs/worlds.md): "
                        "no agent runs in a world before it is fixed; set data.draft_world=true to run in the "
                        "draft anyway")
