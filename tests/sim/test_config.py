"""SimConfig checks itself; the channel spec is the one source of the downlink rule."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from sim.config import SimConfig


def test_downlink_in_the_channel_spec_sets_the_rule() -> None:
    assert SimConfig(scheme="comm", channel="C=4,S=1,D=2,downlink=all").downlink == "all"
    assert SimConfig(scheme="comm", channel="C=4,S=1,D=2").downlink == "uplink_ok"
    same = SimConfig(scheme="comm", channel="C=4,S=1,D=2,downlink=all", downlink="all")
    assert same.downlink == "all"


def test_conflicting_downlink_is_rejected_naming_the_field() -> None:
    with pytest.raises(ValidationError, match="downlink"):
        SimConfig(scheme="comm", channel="C=4,S=1,D=2,downlink=all", downlink="uplink_ok")


def test_sigma_given_twice_is_rejected() -> None:
    with pytest.raises(ValidationError, match="sigma"):
        SimConfig(scheme="comm", channel="C=4,S=1,D=2,sigma=0.1", sigma=0.2)
