"""Episode parameters, composed of parts: floor physics, the planner (navigation scheme and
A*), task assignment, the uplink and the contention channel (a typed
:class:`sim.channel.ChannelConfig`).

Every field is a CLI flag of ``agvbench simulate`` with the same default and its help text
(the CLI reads the descriptions). The defaults the paper fixes are kept (r = 2, kappa_star =
3, 2 safety slots); the ones it leaves open are our choices, documented in
``docs/simulator.md``. Flat construction and reading still work: ``SimConfig(scheme="local",
radius=3, channel="C=60,S=2")`` puts each field into its part, and ``cfg.radius`` reads
``cfg.planner.radius``.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any, ClassVar, Literal

if TYPE_CHECKING:
    from instances.model import Instance

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator
from pydantic.fields import FieldInfo

from sim.channel import ChannelConfig, parse_channel_spec
from sim.channel_config import MAX_SELECT, MAX_STALE, Fallback

Scheme = Literal["uncontrolled", "local", "comm"]
Downlink = Literal["uplink_ok", "all"]
Heuristic = Literal["manhattan", "exact"]
Physics = Literal["paper", "strict"]


def uses_channel(scheme: str) -> bool:
    """Whether episodes of ``scheme`` get a reception trace: comm, and plugin schemes (which
    may ignore it); uncontrolled and local need none."""
    return scheme not in ("uncontrolled", "local")


_FROZEN = ConfigDict(extra="forbid", frozen=True)

# Documented maxima (bench/cli/limits.py shows them in each flag's help): past them an
# allocation (congestion map = horizon x cells, observation = (2r+1)^2) or a loop explodes.
MAX_DELAY = 10**6
MAX_SLOTS = 10**7
MAX_RADIUS = 64
MAX_LOOKAHEAD = 10_000
MAX_SECONDS = 10**6
ONLINE_TIME_LIMIT = 5.0  # the online SA/LNS call's default wall-clock safety cap (s)
#: old assignment fields, now keys of its ``params`` (accepted one more release)
OLD_PARAMS = {"mrta_time_limit": "time_limit", "mrta_iterations": "iterations"}


def _moved_into_params(data: dict[str, Any]) -> dict[str, Any]:
    """``mrta_time_limit``/``mrta_iterations`` (old) -> ``params.time_limit``/``iterations``."""
    old = [k for k in OLD_PARAMS if k in data]
    if not old:
        return data
    new = ", ".join(f"{OLD_PARAMS[k]}: ..." for k in old)
    warnings.warn(
        f"{', '.join(old)}: deprecated, give params={{{new}}}",
        DeprecationWarning,
        stacklevel=2,
    )
    out = {k: v for k, v in data.items() if k not in OLD_PARAMS}
    moved = {OLD_PARAMS[k]: data[k] for k in old if data[k] is not None}
    out["params"] = {**moved, **dict(out.get("params") or {})}
    return out


class FloorConfig(BaseModel):
    """Floor physics: how the shared floor treats moves, conflicts and crowds."""

    model_config = _FROZEN

    physics: Physics = Field(
        default="paper",
        description="Floor physics: paper (shared cells, congestion) or strict (MAPF: one AGV"
        " per cell, no swaps; a conflict is a counted planner fault).",
    )
    collision_delay: int = Field(
        default=3,
        ge=0,
        le=MAX_DELAY,
        description="Slots an AGV is frozen after a collision (its move also fails).",
    )
    collision_jitter: int = Field(
        default=2,
        ge=0,
        le=MAX_DELAY,
        description="Extra U{0..jitter} slots of collision recovery (breaks retry livelock).",
    )
    congestion_delay: int = Field(
        default=3, ge=0, le=MAX_DELAY, description="Slots every AGV in a congested cell is stuck."
    )
    kappa_star: int = Field(
        default=3, ge=2, le=MAX_DELAY, description="AGVs in one cell that make it congested."
    )
    slot_cap: int = Field(
        default=5000,
        ge=1,
        le=MAX_SLOTS,
        description="Slots after which an unfinished episode is a failure (not given: "
        "max(5000, last release + 20 x tasks x ceil(longer side / 10)), scaled to the "
        "instance; given: as is).",
    )
    record_events: bool = Field(
        default=False, description="Keep the event log and the per-slot positions in the result."
    )


class PlannerConfig(BaseModel):
    """Navigation: the scheme and its route planning (space-time A*)."""

    model_config = _FROZEN

    # A name, checked against bench.registry where an episode is composed (sim does not
    # know the registered schemes, nor the plugins).
    scheme: str = Field(
        default="comm",
        min_length=1,
        description="Navigation scheme: uncontrolled, local, comm or a plugin's "
        "package.module:attr (agvbench methods lists them).",
    )
    radius: int = Field(default=2, ge=0, le=MAX_RADIUS, description="Sensing radius r (Manhattan).")
    p_congestion: int = Field(
        default=10,
        ge=0,
        le=MAX_DELAY,
        description="A* penalty for a state whose predicted load is congested.",
    )
    safety_stay: int = Field(
        default=2,
        ge=0,
        le=MAX_LOOKAHEAD,
        description="Extra slots the local scheme stays after yielding.",
    )
    local_memory: int = Field(
        default=48,
        ge=0,
        le=MAX_LOOKAHEAD,
        description="Slots the local scheme remembers crowds it saw (0: memoryless).",
    )
    map_horizon: int = Field(
        default=48, ge=1, le=MAX_LOOKAHEAD, description="Slots ahead covered by the congestion map."
    )
    hold_slots: int = Field(
        default=4,
        ge=0,
        le=MAX_LOOKAHEAD,
        description="Slots an AGV is assumed to stay at its route's last cell.",
    )
    astar_slack: int = Field(
        default=32,
        ge=0,
        le=MAX_LOOKAHEAD,
        description="A* time horizon: shortest distance + this many slots.",
    )
    astar_heuristic: Heuristic = Field(
        default="exact",
        description="A* h: Manhattan (paper) or exact distance (same cost, faster).",
    )
    count_self: bool = Field(
        default=True,
        description="Penalise a state when others' load + 1 >= kappa_star (else load >= kappa).",
    )


class AssignmentConfig(BaseModel):
    """Task assignment at batch releases (online MRTA), or a replayed plan."""

    model_config = _FROZEN

    # A name, checked against bench.registry where an episode is composed.
    mrta: str = Field(
        default="sa",
        min_length=1,
        description="Task assignment at batch releases: a method with an online assigner "
        "(greedy, sa) or a plugin's package.module:attr.",
    )
    params: dict[str, Any] = Field(
        default_factory=dict,
        description="The assigner method's own parameters, validated by its parameter model "
        "as offline (SA/LNS: time_limit, iterations, ...; online its time_limit is "
        f"{ONLINE_TIME_LIMIT:g} s unless given).",
        json_schema_extra={"cli": "param"},
    )
    keep_station_orders: bool = Field(
        default=True,
        description="With --plan: stations follow the plan's station orders if it has them.",
    )

    @model_validator(mode="before")
    @classmethod
    def _old_names(cls, data: Any) -> Any:
        return _moved_into_params(data) if isinstance(data, dict) else data


class UplinkConfig(BaseModel):
    """The comm scheme's uplink without a contention channel, and the map downlink."""

    model_config = _FROZEN

    sigma: float = Field(
        default=0.0,
        ge=0.0,
        le=1.0,
        description="Per-copy uplink error probability.",
        json_schema_extra={"deprecated": "give --channel model=independent,sigma=X,S=N"},
    )
    select: int = Field(
        default=1,
        ge=1,
        le=MAX_SELECT,
        description="Copies (channels) per uplink packet, S.",
        json_schema_extra={"deprecated": "give --channel model=independent,sigma=X,S=N"},
    )
    downlink: Downlink = Field(
        default="uplink_ok",
        description="Map broadcast reaches: AGVs whose uplink got through, or all.",
    )

    fallback: Fallback = Field(
        default="none",
        description="comm with a stale map: none (plan on it as on a fresh one) or local (the "
        "paper's fallback: the local scheme's safety stay, stale routes uncertain).",
    )
    stale_after: int = Field(
        default=0,
        ge=0,
        le=MAX_STALE,
        description="With fallback=local: a map or route older than this many slots is stale "
        "(0: any but this slot's broadcast).",
    )

    @field_validator("downlink", mode="before")
    @classmethod
    def _downlink_spelling(cls, value: Any) -> Any:
        return "uplink_ok" if value == "uplink-ok" else value


PARTS: dict[str, type[BaseModel]] = {
    "floor": FloorConfig,
    "planner": PlannerConfig,
    "assignment": AssignmentConfig,
    "uplink": UplinkConfig,
}
#: flat field name -> the part that holds it
_FLAT = {name: part for part, model in PARTS.items() for name in model.model_fields}


#: readings of the comm scheme a channel spec may set (``downlink=``, ``fallback=``, ...)
SCHEME_READINGS = ("downlink", "fallback", "stale_after")


def _one_source(uplink: dict[str, Any], name: str, value: Any) -> None:
    """The channel spec's ``name`` sets the uplink part's; a different explicit value there
    is an error (one source of truth)."""
    said = uplink.get(name, value)
    said = str(said).replace("-", "_") if isinstance(value, str) else said
    if said != value:
        raise ValueError(f"{name}: the channel spec says {value}, {name} says {said}")
    uplink[name] = value


def scaled_slot_cap(inst: Instance) -> int:
    """The default slot cap: 5000 for the paper's floors, more for more tasks or a larger
    floor (every task may take a floor crossing), at most ``MAX_SLOTS``. The paper's 240
    tasks on 10 x 10 give 180 + 4800 < 5000, so its episodes keep the cap of 5000."""
    last = max((b.release for b in inst.batches), default=0)
    cross = -(-max(inst.width, inst.height) // 10)
    return min(MAX_SLOTS, max(5000, last + 20 * inst.n_tasks * cross))


class SimConfig(BaseModel):
    """One episode's configuration (validated; frozen), made of its parts."""

    model_config = _FROZEN

    floor: FloorConfig = Field(default_factory=FloorConfig, description="Floor physics.")
    planner: PlannerConfig = Field(default_factory=PlannerConfig, description="Navigation.")
    assignment: AssignmentConfig = Field(
        default_factory=AssignmentConfig, description="Task assignment."
    )
    uplink: UplinkConfig = Field(default_factory=UplinkConfig, description="Uplink, downlink.")
    channel: ChannelConfig | None = Field(
        default=None,
        description="Channel model and its parameters (None: ideal or independent errors); on "
        "the CLI a spec 'C=60,S=2,D=2,sigma=0.1[,schedule=fixed][,senders=busy]"
        "[,model=tdma|silent|independent|ideal|file|package.module:attr]' "
        "(sim.channel_config, docs/channel.md).",
        json_schema_extra={"spec": True},
    )

    def cap_for(self, inst: Instance) -> int:
        """The slot cap of an episode of ``inst``: ``slot_cap`` if it was given, else
        :func:`scaled_slot_cap` (a 4000-task episode must not fail at 5000 slots)."""
        if "slot_cap" in self.floor.model_fields_set:
            return int(self.floor.slot_cap)
        return scaled_slot_cap(inst)

    if TYPE_CHECKING:  # flat reading (``cfg.radius``), delegated to the parts by
        # __getattr__; ClassVar only so that type checkers do not take them for fields
        physics: ClassVar[Physics]
        collision_delay: ClassVar[int]
        collision_jitter: ClassVar[int]
        congestion_delay: ClassVar[int]
        kappa_star: ClassVar[int]
        slot_cap: ClassVar[int]
        record_events: ClassVar[bool]
        scheme: ClassVar[str]
        radius: ClassVar[int]
        p_congestion: ClassVar[int]
        safety_stay: ClassVar[int]
        local_memory: ClassVar[int]
        map_horizon: ClassVar[int]
        hold_slots: ClassVar[int]
        astar_slack: ClassVar[int]
        astar_heuristic: ClassVar[Heuristic]
        count_self: ClassVar[bool]
        mrta: ClassVar[str]
        params: ClassVar[dict[str, Any]]
        keep_station_orders: ClassVar[bool]
        sigma: ClassVar[float]
        select: ClassVar[int]
        downlink: ClassVar[Downlink]
        fallback: ClassVar[Fallback]
        stale_after: ClassVar[int]

    def __init__(self, **data: Any) -> None:
        """Parts, or their fields flat (``SimConfig(scheme="local", radius=3)``)."""
        super().__init__(**data)

    def __getattr__(self, name: str) -> Any:
        part = _FLAT.get(name)
        if part is None:
            return super().__getattr__(name)  # type: ignore[misc]
        return getattr(getattr(self, part), name)

    @classmethod
    def field(cls, name: str) -> FieldInfo:
        """The field ``name`` (flat or a part's name) with its default and description."""
        part = _FLAT.get(name)
        return (PARTS[part] if part else cls).model_fields[name]

    @model_validator(mode="before")
    @classmethod
    def _compose(cls, data: Any) -> Any:
        """Flat fields go into their parts; a channel spec string is parsed; a ``downlink=``
        inside the spec sets the downlink (one source of truth)."""
        if not isinstance(data, dict):
            return data
        data = _moved_into_params(data)
        out: dict[str, Any] = {k: v for k, v in data.items() if k not in _FLAT}
        for part in PARTS:
            given = out.get(part, {})
            given = given.model_dump() if isinstance(given, BaseModel) else dict(given)
            flat = {k: v for k, v in data.items() if _FLAT.get(k) == part}
            if flat or part in out:
                out[part] = {**given, **flat}
        chan = out.get("channel")
        if isinstance(chan, str):
            chan = out["channel"] = parse_channel_spec(chan)
        elif isinstance(chan, dict):
            chan = out["channel"] = ChannelConfig(**chan)
        if isinstance(chan, ChannelConfig):
            for name in SCHEME_READINGS:
                if name in chan.model_fields_set:
                    _one_source(out.setdefault("uplink", {}), name, getattr(chan, name))
        return out

    @model_validator(mode="after")
    def _consistent(self) -> SimConfig:
        if self.channel is not None and self.uplink.sigma > 0:
            raise ValueError("sigma: give the error inside the channel spec, not both")
        if self.uplink.fallback != "none" and self.floor.physics == "strict":
            raise ValueError("fallback: the local fallback is defined for paper physics only")
        return self

    @property
    def congestion_threshold(self) -> int:
        """Load of *other* AGVs at which a state is penalised (kappa_star - 1 with count_self;
        1 under strict physics, where a cell holds one AGV)."""
        if self.floor.physics == "strict":
            return 1
        kappa = self.floor.kappa_star
        return kappa - 1 if self.planner.count_self else kappa
