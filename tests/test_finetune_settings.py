"""The skill VAE's fine-tuning data setting (``finetune.skill_vae.demo_share``): offline windows
mixed in below 1 (the default 0.1) for the same number of steps; 1.0, the demo alone (paper C.2),
with the key of versions fine-tuned before the setting existed; a one-line error outside (0, 1]."""

from __future__ import annotations

import pytest

from lit_switch.errors import UserError
from lit_switch.stages.finetune import _key_settings, component_cfg, demo_only, finetune_key


def test_the_default_mixes_and_the_demo_alone_keeps_the_earlier_key(smoke_cfg):
    cfg = smoke_cfg()
    assert not demo_only(cfg, "skill_vae") and demo_only(cfg, "distance") and not demo_only(cfg, "gcbc")
    assert _key_settings(cfg, "skill_vae")["demo_share"] == 0.1
    alone = smoke_cfg("finetune.skill_vae.demo_share=1.0")
    assert demo_only(alone, "skill_vae")
    assert "demo_share" not in _key_settings(alone, "skill_vae")        # versions from before stay reusable


def test_the_progress_bar_does_not_change_the_key_and_a_fit_setting_does(smoke_cfg):
    def key(*overrides):
        return finetune_key(smoke_cfg(*overrides), "gcbc", "models:/lit-switch-gcbc/1", "demo", "data")

    # the CLI draws the bar, paper jobs do not: the same fit, so one version serves both
    assert key("trainer.progress_bar=true") == key("trainer.progress_bar=false")
    last = "finetune.gcbc.ema=null"  # the last step's weights: the chunking is not part of the fit
    assert key("trainer.steps_per_call=1", last) == key(last)
    assert key("trainer.progress_bar=true", "trainer.steps_per_call=1") != key()  # the default EMA averages per chunk
    assert key("trainer.precision=bf16-mixed") != key()
    assert key("finetune.gcbc.max_steps=7") != key()


def test_a_mixed_batch_takes_the_same_steps_with_the_demo_share_of_it(smoke_cfg, fake_dataset):
    from lit_switch.stages.inputs import read_inputs
    from lit_switch.stages.resolve import inputs_of

    demos = read_inputs(inputs_of(smoke_cfg(f"out={fake_dataset}", "task=task1"))).demos[:1]
    alone = component_cfg(smoke_cfg("finetune.skill_vae.demo_share=1.0"), "skill_vae", demos).skill_vae
    mixed = component_cfg(smoke_cfg("finetune.skill_vae.demo_share=0.25"), "skill_vae", demos).skill_vae
    assert alone.demo_share == 0.0 and mixed.demo_share == 0.25          # 0.0: every row is the demo's (no mixing)
    assert mixed.max_steps == alone.max_steps > 0 and mixed.batch_size == alone.batch_size


@pytest.mark.parametrize("share", ["0.0", "1.5", "-0.1"])
def test_a_share_outside_0_1_is_a_one_line_error(smoke_cfg, share):
    with pytest.raises(UserError, match=r"demo_share=.* is outside \(0, 1\]: use 1.0"):
        demo_only(smoke_cfg(f"finetune.skill_vae.demo_share={share}"), "skill_vae")


def _traj(still: int, T: int = 12, step: float = 0.05):
    """Arm joints still for ``still`` steps (0.001 rad jitter, under PAUSE_TOL), then moving ``step`` rad a step."""
    import numpy as np

    from lit_switch.data.trajectory import Trajectory

    obs = np.zeros((T + 1, 59), dtype=np.float32)
    for t in range(1, T + 1):
        obs[t, :7] = obs[t - 1, :7] + (0.001 * (-1) ** t if t <= still else step)
    return Trajectory(observations=obs, actions=np.arange(T * 9, dtype=np.float32).reshape(T, 9) / (T * 9),
                      rewards=np.zeros(T, np.float32), completions=np.zeros((T, 7), bool), object_state=None,
                      tasks=("microwave", "kettle", "light switch", "slide cabinet"))


def test_the_start_pause_is_the_leading_still_steps_and_is_left_out_of_the_fit_when_asked(smoke_cfg):
    from lit_switch.data.targets import demo_fingerprint
    from lit_switch.data.trajectory import start_pause, without_start_pause
    from lit_switch.stages.finetune import fit_demos

    assert start_pause(_traj(4)) == 4 and start_pause(_traj(0)) == 0
    assert start_pause(_traj(12)) == 0                                   # never moves: nothing to cut
    d = _traj(4)
    cut = without_start_pause(d)
    assert len(cut) == len(d) - 4 and cut.meta["start_pause"] == 4
    assert (cut.observations == d.observations[4:]).all() and (cut.actions == d.actions[4:]).all()
    assert len(without_start_pause(_traj(0))) == 12                      # moves at once: nothing cut

    off, on = smoke_cfg(), smoke_cfg("finetune.gcbc.skip_start_pause=true")
    assert fit_demos(off, "gcbc", [d])[0] is d                           # the default fits the demo as recorded
    assert len(fit_demos(on, "gcbc", [d])[0]) == len(d) - 4
    assert fit_demos(on, "bc", [d])[0] is d                              # per component
    # the key changes through the fitted demos' fingerprint, not the setting: no pause, same key
    assert demo_fingerprint(fit_demos(on, "gcbc", [d])) != demo_fingerprint([d])
    assert demo_fingerprint(fit_demos(on, "gcbc", [_traj(0)])) == demo_fingerprint([_traj(0)])
    assert "skip_start_pause" not in _key_settings(on, "gcbc")


def test_a_gcbc_lr_or_ema_of_null_keeps_the_earlier_key(smoke_cfg, fake_dataset):
    from omegaconf import open_dict

    def key(cfg):
        return finetune_key(cfg, "gcbc", "models:/lit-switch-gcbc/1", "demo", "data")

    last = smoke_cfg("finetune.gcbc.ema=null")  # the last step's weights, as before .ema existed
    before = smoke_cfg()
    with open_dict(before):
        del before.finetune.gcbc["lr"]  # the config before finetune.gcbc.lr and .ema existed
        del before.finetune.gcbc["ema"]
    assert key(last) == key(before)
    assert key(smoke_cfg("finetune.gcbc.ema=null", "finetune.gcbc.lr=5e-5")) != key(last)
    assert key(smoke_cfg()) != key(last)  # the default averages (0.999): a new fit, not a stale reuse
    ema = smoke_cfg("finetune.gcbc.ema=0.999")   # the average is updated per chunk: the chunk is then part of the fit
    assert key(ema) != key(smoke_cfg("finetune.gcbc.ema=0.999", "trainer.steps_per_call=1"))
    assert _key_settings(smoke_cfg("finetune.gcbc.lr=5e-5"), "gcbc")["lr"] == 5e-5
    assert "lr" in _key_settings(smoke_cfg(), "skill_vae")  # its null lr was always keyed
