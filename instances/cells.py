"""Cell vocabulary shared by the instance model and its checks (below both in the imports)."""

from __future__ import annotations

from enum import IntEnum

import numpy as np

Cell = tuple[int, int]
UNREACHABLE = np.iinfo(np.int32).max // 4


class CellKind(IntEnum):
    FREE = 0
    STATION = 1
    BLOCKED = 2
