"""The validator's verdict: PASS, FAIL (with reasons) or INVALID (unreadable input), and its JSON form."""
import json
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

PASS, FAIL, INVALID = "PASS", "FAIL", "INVALID"
EXIT_CODES = {PASS: 0, FAIL: 1, INVALID: 2}
#: where a plan is judged from (Report.plan["start"]["from"])
START_GIVEN, START_FIRST_POINT = "current state", "first point"


@dataclass
class Violation:
    """The first offence of one check on one joint (or link pair, or axis)."""
    check: str
    message: str
    joint: Optional[str] = None
    time: Optional[float] = None
    waypoint: Optional[int] = None
    value: Optional[float] = None
    limit: Optional[float] = None
    count: int = 1
    source: str = ""  # which data showed it: waypoints, dense, finite differences, simulation

    def to_dict(self):
        return {k: _jsonable(v) for k, v in self.__dict__.items()}


@dataclass
class Report:
    verdict: str = PASS
    reasons: List[str] = field(default_factory=list)
    violations: List[Violation] = field(default_factory=list)
    checks: Dict[str, dict] = field(default_factory=dict)
    plan: dict = field(default_factory=dict)
    dynamic: Optional[dict] = None
    notes: List[str] = field(default_factory=list)
    options: dict = field(default_factory=dict)
    # arrays for plots (not in the JSON): t, q, qd, qdd, tau, ee; sim: t, q, q_des, ee
    samples: dict = field(default_factory=dict, repr=False)
    sim: dict = field(default_factory=dict, repr=False)

    @property
    def passed(self):
        return self.verdict == PASS

    @property
    def exit_code(self):
        return EXIT_CODES[self.verdict]

    @property
    def failed_checks(self):
        return sorted({v.check for v in self.violations})

    def set_check(self, name, status, **details):
        self.checks[name] = {"status": status, **{k: _jsonable(v) for k, v in details.items()}}

    def fail(self, violations, name, summary=None):
        """Record a check's violations (list of Violation, first offence per joint); one reason per check."""
        if not violations:
            return
        violations = sorted(violations, key=lambda v: (math.inf if v.time is None or not math.isfinite(v.time)
                                                       else v.time, v.waypoint if v.waypoint is not None else 0))
        self.violations.extend(violations)
        first = violations[0]
        reason = summary or first.message
        if len(violations) > 1:
            others = ", ".join(sorted({v.joint for v in violations[1:] if v.joint and v.joint != first.joint}))
            if others:
                reason += f" (also {others})"
        self.reasons.append(reason)
        self.verdict = FAIL if self.verdict != INVALID else INVALID

    def set_start(self, start, first_point):
        """Record where the plan is judged from: ``start`` (the robot's current state, the controller joins
        the plan onto it from rest) or, when None, the plan's first point (said in a note)."""
        given = start is not None
        q = start if given else first_point
        self.plan["start"] = {"from": START_GIVEN if given else START_FIRST_POINT,
                              "positions": None if q is None else [float(x) for x in np.ravel(q)]}
        if not given:
            self.notes.append("start: no current state given; judged from the plan's first point (at rest)")

    @property
    def start_from(self):
        """START_GIVEN, START_FIRST_POINT or None (the plan was not read)."""
        return (self.plan.get("start") or {}).get("from")

    def finish(self):
        if self.verdict != INVALID:
            self.verdict = FAIL if self.reasons else PASS
        return self

    def summary(self):
        lines = [f"{self.verdict}: {self.plan.get('source', '<plan>')}"
                 + (f" (from the {self.start_from})" if self.start_from else "")]
        lines += [f"  - {r}" for r in self.reasons]
        return "\n".join(lines)

    def to_dict(self):
        return {
            "verdict": self.verdict, "passed": self.passed, "reasons": list(self.reasons),
            "failed_checks": self.failed_checks,
            "violations": [v.to_dict() for v in self.violations],
            "checks": _jsonable(self.checks), "plan": _jsonable(self.plan),
            "dynamic": _jsonable(self.dynamic), "notes": list(self.notes), "options": _jsonable(self.options),
        }

    def to_json(self, indent=2):
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)


def _jsonable(v):
    """numpy and non-finite floats to strict JSON (NaN/inf as strings)."""
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return f if math.isfinite(f) else str(f)
    return v
