"""Which registered versions an evaluation reads (``evaluation.assemble.resolve_uris``)."""

from __future__ import annotations

from dataclasses import dataclass

from lit_switch.specs.store import Store


@dataclass(frozen=True)
class ModelsSpec:
    """``source``: the alias fine-tuning starts from; ``finetuned``: ``evaluate.alias`` or the
    fine-tuned alias of the run; ``wants_finetuned``: whether the fine-tuned versions are asked for
    (``evaluate.alias`` set or ``demos`` > 0); ``explicit``: the ``evaluate.models.<role>`` given
    (role, URI or pulled folder); ``prefix``: ``registry.prefix`` of the registered names."""

    store: Store
    task_name: str
    source: str
    finetuned: str
    wants_finetuned: bool
    demos: int
    finetune_skills: bool = True
    explicit: tuple[tuple[str, str], ...] = ()
    prefix: str = "lit-switch-"

    def registered_name(self, component: str) -> str:
        return f"{self.prefix}{component}"

    def explicit_uri(self, role: str) -> str | None:
        return dict(self.explicit).get(role)
