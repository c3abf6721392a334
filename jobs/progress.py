"""Reading the ``progress.json`` the solver rewrites (atomically) about once a second."""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path


@dataclass(frozen=True)
class Progress:
    step: int
    time: float          # simulated time, s
    t_end: float         # simulated time the run ends at, s
    wall_seconds: float | None
    eta_seconds: float | None
    state: str | None    # the solver's own view: running | succeeded | failed | interrupted
    message: str | None

    @property
    def fraction(self) -> float:
        if self.t_end <= 0:
            return 0.0
        return min(1.0, max(0.0, self.time / self.t_end))

    def eta(self) -> float | None:
        """The solver's estimate, else a straight-line one from the wall time so far."""
        if self.eta_seconds is not None:
            return self.eta_seconds
        if self.wall_seconds and 0.0 < self.fraction < 1.0:
            return self.wall_seconds * (1.0 - self.fraction) / self.fraction
        return None

    def to_dict(self) -> dict:
        out = asdict(self)
        out["fraction"] = self.fraction
        out["eta_seconds"] = self.eta()
        return out


def read_progress(path: Path) -> Progress | None:
    """The latest progress, or None while there is none (not started, or unreadable)."""
    try:
        data = json.loads(Path(path).read_text())
        return Progress(step=int(data["step"]), time=float(data["time"]), t_end=float(data["t_end"]),
                        wall_seconds=_maybe_float(data.get("wall_seconds")),
                        eta_seconds=_maybe_float(data.get("eta_seconds")),
                        state=data.get("state"), message=data.get("message"))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _maybe_float(value) -> float | None:
    return None if value is None else float(value)
