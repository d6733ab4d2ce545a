"""Contact stages of an f_u trace, counted as the skill's status and debounced edges see them."""

import numpy as np
import pytest

from core.errors import ParameterError
from core.skills import contact_stages


def test_contact_stages_counts_rising_edges():
    hump = np.concatenate([np.linspace(0, 8, 20), np.linspace(8, 0, 5)])
    assert contact_stages(np.zeros(10)) == 0
    assert contact_stages(hump) == 1
    assert contact_stages(np.concatenate([hump, np.zeros(5), hump * 2])) == 2
    assert contact_stages([5.0, 5.0, 5.0]) == 0  # not above
    chatter = np.tile([4.9, 5.1], 30)  # noise around F_c: a plain crossing every other sample
    assert contact_stages(chatter) == 30
    assert contact_stages(chatter, hysteresis_N=1.0) == 1
    # The band latches the flag at the first 5.1 N: held for two samples, one stage (the
    # skill's status reads C = 1 throughout and its debounced edge fires).
    assert contact_stages(chatter, hysteresis_N=1.0, min_ticks=2) == 1
    # Without a band the flag flips every sample and never holds two: no stage.
    assert contact_stages(chatter, min_ticks=2) == 0
    # A short spike over F_c that stays above the release level counts; one that falls below
    # it within the debounce does not.
    spike = np.array([0.0, 5.5, 4.5, 4.5, 4.5, 0.0, 0.0, 0.0])
    assert contact_stages(spike, hysteresis_N=1.0, min_ticks=3) == 1
    assert contact_stages(spike, hysteresis_N=0.2, min_ticks=3) == 0
    with pytest.raises(ParameterError, match="min_ticks"):
        contact_stages(chatter, min_ticks=0)
