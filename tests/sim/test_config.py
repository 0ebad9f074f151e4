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


def test_config_is_composed_of_parts_and_flat_construction_still_works() -> None:
    from sim.channel import ChannelConfig
    from sim.config import AssignmentConfig, FloorConfig, PlannerConfig

    flat = SimConfig(scheme="local", radius=3, mrta="greedy", slot_cap=99, channel="C=4,S=2")
    parts = SimConfig(
        planner=PlannerConfig(scheme="local", radius=3),
        assignment=AssignmentConfig(mrta="greedy"),
        floor=FloorConfig(slot_cap=99),
        channel=ChannelConfig(channels=4, select=2),
    )
    assert flat == parts
    assert flat.planner.radius == flat.radius == 3 and flat.floor.slot_cap == 99
    assert isinstance(flat.channel, ChannelConfig) and flat.channel.select == 2
    # a part given whole and one of its fields flat: the flat field wins
    assert SimConfig(planner=PlannerConfig(radius=1), radius=4).radius == 4
    with pytest.raises(AttributeError):
        _ = flat.no_such_field


def test_fields_know_their_part_description_and_default() -> None:
    f = SimConfig.field("radius")
    assert f.default == 2 and "Sensing radius" in (f.description or "")
    assert "Channel model" in (SimConfig.field("channel").description or "")
    with pytest.raises(ValidationError, match="radius"):
        SimConfig(radius=-1)
    with pytest.raises(ValidationError, match="extra"):
        SimConfig(radiuss=1)
