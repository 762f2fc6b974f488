"""The scripted FrankaKitchen-v1 expert: record_episode(tasks, seed) -> EpisodeRecord."""

from lit_switch.kitchen.expert.episode import EpisodeRecord, record_episode

__all__ = ["EpisodeRecord", "record_episode"]
