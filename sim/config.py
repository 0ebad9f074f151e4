"""Episode parameters: scheme, task assignment, floor physics, planner and channel.

Every field is a CLI flag of ``agvbench simulate`` with the same default. The defaults the
paper fixes are kept (r = 2, kappa_star = 3, 2 safety slots); the ones it leaves open are
our choices, documented in ``docs/simulator.md``.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

Scheme = Literal["uncontrolled", "local", "comm"]
Downlink = Literal["uplink_ok", "all"]
Heuristic = Literal["manhattan", "exact"]
Physics = Literal["paper", "strict"]


def uses_channel(scheme: str) -> bool:
    """Whether episodes of ``scheme`` get a reception trace: comm, and plugin schemes (which
    may ignore it); uncontrolled and local need none."""
    return scheme not in ("uncontrolled", "local")


class SimConfig(BaseModel):
    """One episode's configuration (validated; frozen)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    # Names, checked against bench.registry where an episode is composed (sim does not know
    # the registered methods and schemes, nor the plugins).
    scheme: str = Field(
        default="comm",
        min_length=1,
        description="Navigation scheme: uncontrolled, local, comm or a plugin's "
        "package.module:attr (agvbench methods lists them).",
    )
    mrta: str = Field(
        default="sa",
        min_length=1,
        description="Task assignment at batch releases: a method with an online assigner "
        "(greedy, sa) or a plugin's package.module:attr.",
    )
    mrta_time_limit: float = Field(
        default=5.0,
        gt=0,
        description="Safety time cap (s) of one SA/LNS call (a cut makes a run irreproducible).",
    )
    mrta_iterations: int | None = Field(
        default=None,
        ge=1,
        description="SA/LNS iterations per release (None: one full cooling schedule).",
    )
    physics: Physics = Field(
        default="paper",
        description="Floor physics: paper (shared cells, congestion) or strict (MAPF: one AGV"
        " per cell, no swaps; a conflict is a counted planner fault).",
    )
    collision_delay: int = Field(
        default=3,
        ge=0,
        description="Slots an AGV is frozen after a collision (its move also fails).",
    )
    collision_jitter: int = Field(
        default=2,
        ge=0,
        description="Extra U{0..jitter} slots of collision recovery (breaks retry livelock).",
    )
    congestion_delay: int = Field(
        default=3, ge=0, description="Slots every AGV in a congested cell is stuck."
    )
    radius: int = Field(default=2, ge=0, description="Sensing radius r (Manhattan).")
    kappa_star: int = Field(default=3, ge=2, description="AGVs in one cell that make it congested.")
    p_congestion: int = Field(
        default=10, ge=0, description="A* penalty for a state whose predicted load is congested."
    )
    safety_stay: int = Field(
        default=2, ge=0, description="Extra slots the local scheme stays after yielding."
    )
    local_memory: int = Field(
        default=48,
        ge=0,
        description="Slots the local scheme remembers crowds it saw (0: memoryless).",
    )
    slot_cap: int = Field(
        default=5000, ge=1, description="Slots after which an unfinished episode is a failure."
    )
    sigma: float = Field(
        default=0.0, ge=0.0, le=1.0, description="Per-copy uplink error probability."
    )
    select: int = Field(default=1, ge=1, description="Copies (channels) per uplink packet, S.")
    channel: str | None = Field(
        default=None,
        description="Channel spec, e.g. 'C=60,S=2,D=2,sigma=0.1[,schedule=fixed][,senders=busy]"
        "[,mode=tdma|silent]' (sim.channel, docs/channel.md).",
    )
    downlink: Downlink = Field(
        default="uplink_ok",
        description="Map broadcast reaches: AGVs whose uplink got through, or all.",
    )
    map_horizon: int = Field(
        default=48, ge=1, description="Slots ahead covered by the congestion map."
    )
    hold_slots: int = Field(
        default=4, ge=0, description="Slots an AGV is assumed to stay at its route's last cell."
    )
    astar_slack: int = Field(
        default=32, ge=0, description="A* time horizon: shortest distance + this many slots."
    )
    astar_heuristic: Heuristic = Field(
        default="exact",
        description="A* h: Manhattan (paper) or exact distance (same cost, faster).",
    )
    count_self: bool = Field(
        default=True,
        description="Penalise a state when others' load + 1 >= kappa_star (else load >= kappa).",
    )
    keep_station_orders: bool = Field(
        default=True,
        description="With --plan: stations follow the plan's station orders if it has them.",
    )
    record_events: bool = Field(
        default=False, description="Keep the event log and the per-slot positions in the result."
    )

    @field_validator("channel")
    @classmethod
    def _channel_spec(cls, spec: str | None) -> str | None:
        """A bad spec fails here, before any work (the message names the key)."""
        if spec is not None:
            from sim.channel import parse_channel_spec

            parse_channel_spec(spec)
        return spec

    @field_validator("downlink", mode="before")
    @classmethod
    def _downlink_spelling(cls, value: Any) -> Any:
        return "uplink_ok" if value == "uplink-ok" else value

    @model_validator(mode="before")
    @classmethod
    def _downlink_from_channel(cls, data: Any) -> Any:
        """A ``downlink=`` inside the channel spec sets ``downlink`` (one source of truth)."""
        spec = data.get("channel") if isinstance(data, dict) else None
        if not isinstance(spec, str) or "downlink=" not in spec.replace(" ", ""):
            return data
        from sim.channel import parse_channel_spec

        dl = parse_channel_spec(spec).downlink
        if str(data.get("downlink", dl)).replace("-", "_") != dl:
            raise ValueError(
                f"downlink: the channel spec says {dl}, downlink says {data['downlink']}"
            )
        return {**data, "downlink": dl}

    @model_validator(mode="after")
    def _consistent(self) -> SimConfig:
        if self.channel is not None and self.sigma > 0:
            raise ValueError("sigma: give the error inside the channel spec, not both")
        return self

    @property
    def congestion_threshold(self) -> int:
        """Load of *other* AGVs at which a state is penalised (kappa_star - 1 with count_self;
        1 under strict physics, where a cell holds one AGV)."""
        if self.physics == "strict":
            return 1
        return self.kappa_star - 1 if self.count_self else self.kappa_star
