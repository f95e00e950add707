"""experiments/diagnostics/standing_frames.py: the expert's waits counted the way the
stationary filter sees them, those at red lights apart."""

from __future__ import annotations

import numpy as np

from experiments.diagnostics.standing_frames import standing_frames
from tests.helpers import driving_episode


def test_a_wait_at_a_red_light_is_counted_standing_until_its_last_moments(tmp_path):
    episode = driving_episode(frames=40)  # the light: red in frames 0-9 and 20-29
    episode._ego[:25, 0] = 140.0  # stands 10 m before the stop line until frame 25, then drives
    episode._ego[:25, 3] = 0.0
    episode._ego[25:40, 0] = 140.0 + 2.0 * np.arange(1, 16)  # 10 m/s
    episode.save(tmp_path / "waiting_000000.npz")
    header, row = standing_frames(tmp_path, keep=1.0).splitlines()
    values = dict(zip(header.split(), row.split(), strict=True))
    # 30 frames with a full 10-step future: 0..14 stand through it, 15..24 stand but move
    # within it, 25..29 drive; of these the light holds 0..9 and 20..24
    assert values["scenario"] == "waiting" and values["frames"] == "30"
    assert (values["standing"], values["kept"], values["moving"]) == ("15", "15", "10")
    assert (values["standing_at_light"], values["moving_at_light"]) == ("10", "5")
    assert values["moving_share_all"] == "0.40" and values["at_light_all"] == "0.33"
    assert values["released"] == "19"  # held 0..9 and 20..28, green from 10 and from 30
    thinned = dict(zip(header.split(), standing_frames(tmp_path, keep=0.0).splitlines()[1]
                       .split(), strict=True))
    assert thinned["kept"] == "0" and thinned["moving_share_thinned"] == "1.00"
