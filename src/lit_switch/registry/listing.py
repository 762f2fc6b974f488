"""The registered versions of this project's components, one plain dict each."""

from __future__ import annotations

from omegaconf import DictConfig

from lit_switch.registry.store import client


def list_versions(cfg: DictConfig, components: tuple[str, ...] = ()) -> list[dict]:
    """Every version of every ``<prefix><component>`` registered model.

    Each: ``{"component", "name", "version", "aliases", "preset", "finetuned_from", "uri", "run_id",
    "tags"}``, ordered by ``components`` (then by name) and version. ``uri`` is
    ``models:/<name>/<version>``; ``preset`` (the preset it was trained with) and
    ``finetuned_from`` (the source version's URI) come from the version's tags, None if absent.
    """
    c = client(cfg)
    prefix = str(cfg.registry.prefix)
    out = []
    for rm in c.search_registered_models(filter_string=f"name LIKE '{prefix}%'"):
        aliases: dict[str, list[str]] = {}
        for alias, ver in (c.get_registered_model(rm.name).aliases or {}).items():
            aliases.setdefault(str(ver), []).append(alias)
        for mv in c.search_model_versions(f"name='{rm.name}'"):
            out.append({
                "component": mv.tags.get("component", rm.name[len(prefix):]),
                "name": rm.name,
                "version": int(mv.version),
                "aliases": sorted(aliases.get(str(mv.version), [])),
                "preset": mv.tags.get("preset"),
                "finetuned_from": mv.tags.get("finetuned_from"),
                "uri": f"models:/{rm.name}/{mv.version}",
                "run_id": mv.run_id,
                "tags": dict(mv.tags),
            })
    order = {name: i for i, name in enumerate(components)}
    out.sort(key=lambda d: (order.get(d["component"], len(order)), d["name"], d["version"]))
    return out
