"""One way to declare a parameter: type, unit, range, meaning and the source of its default.

Every parameter of the package — the motor's (:mod:`trum_ros.model.params`), the servo's
and the ROS nodes' own — is a dataclass field made by :func:`param`. The field's default
gives the type; :class:`ParamSpec` in its metadata gives the rest. :func:`build` makes a
dataclass from a mapping (YAML, ``--set`` overrides, ROS parameters), rejecting unknown
keys and values of the wrong type or out of range with an error that names the key, the
value and the allowed range; the ROS nodes turn the same specs into parameter descriptors
(:mod:`trum_ros.nodes.parameters`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any


class ParameterError(ValueError):
    """A parameter file, override or value is malformed, unknown or out of range."""


#: unit of a name's suffix (the longest suffix that matches wins); SI throughout
UNIT_SUFFIXES = {
    "_m": "m", "_m2": "m²", "_m_s": "m/s", "_per_m": "1/m", "_1_m": "1/m",
    "_s": "s", "_1_s": "1/s", "_1_s2": "1/s²", "_Hz": "Hz", "_rpm": "rev/min",
    "_rad": "rad", "_rad_s": "rad/s", "_rad_s2": "rad/s²",
    "_kg": "kg", "_kg_m2": "kg·m²", "_kg_m3": "kg/m³",
    "_N": "N", "_N_m": "N/m", "_N_m3": "N/m³", "_Nm": "N·m", "_Nm_rad": "N·m/rad", "_N_V": "N/V",
    "_Pa": "Pa", "_Pa_s_m": "Pa·s/m", "_V": "V", "_F": "F", "_C_N": "C/N", "_W": "W",
    "_track": "track", "_track_s": "track/s", "_track_s2": "track/s²",
}


@dataclass(frozen=True)
class Plausible:
    """The values an unmeasured parameter could plausibly take, and why.

    Attributes
    ----------
    lo, hi : the closed plausible range (lo < hi).
    why : the reason for the range (its source or the physical argument).
    """

    lo: float
    hi: float
    why: str

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.lo < self.hi) or not self.why:
            raise ValueError(f"plausible range [{self.lo}, {self.hi}] needs finite lo < hi and a reason")

    @property
    def log_uniform(self) -> bool:
        """Whether the range spans a decade or more of positive values (then it is sampled
        uniformly in its logarithm)."""
        return self.lo > 0 and self.hi / self.lo >= 10.0

    def from_unit(self, u: float) -> float:
        """The value at ``u`` ∈ [0, 1] of the range (log-uniform or uniform)."""
        if self.log_uniform:
            return float(self.lo * (self.hi / self.lo) ** u)
        return float(self.lo + (self.hi - self.lo) * u)

    def __str__(self) -> str:
        return f"[{self.lo:g}, {self.hi:g}]" + (" (log)" if self.log_uniform else "")


@dataclass(frozen=True)
class ParamSpec:
    """What a parameter means and what it accepts (the metadata of a :func:`param` field).

    Attributes
    ----------
    description : what the parameter means.
    source : where the default comes from (a thesis table, equation or section, or
        "assumed" and why).
    lo, hi : the allowed closed range of a number (None: open on that side).
    unit : the SI unit; None: from the field name's suffix (:data:`UNIT_SUFFIXES`),
        ``"1"`` for a dimensionless number, ``""`` for a text.
    choices : the allowed values of a text.
    read_only : a ROS parameter that is read once, at start.
    nan_means : what NaN stands for, where NaN is an allowed value.
    plausible : the plausible range of a parameter without a thesis or datasheet value
        (None: the default is given, or the parameter is not uncertain).
    """

    description: str
    source: str
    lo: float | None = None
    hi: float | None = None
    unit: str | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False
    nan_means: str = ""
    plausible: Plausible | None = None

    def unit_of(self, name: str) -> str:
        """The unit of field ``name``: the explicit one or its suffix's ("" if neither)."""
        if self.unit is not None:
            return self.unit
        matches = [suffix for suffix in UNIT_SUFFIXES if name.endswith(suffix)]
        return UNIT_SUFFIXES[max(matches, key=len)] if matches else ""

    def allowed(self) -> str:
        """The accepted values in words (for errors and ROS descriptors)."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.lo is None and self.hi is None:
            return "any finite value" + (f" or NaN ({self.nan_means})" if self.nan_means else "")
        text = f"[{self.lo}, {self.hi}]"
        return text + (f" or NaN ({self.nan_means})" if self.nan_means else "")


def param(default: Any, lo: float | None = None, hi: float | None = None, *, source: str,
          description: str = "", unit: str | None = None, choices: tuple[str, ...] | None = None,
          read_only: bool = False, nan_means: str = "", plausible: Plausible | None = None) -> Any:
    """A dataclass field with its :class:`ParamSpec` (see there for the arguments).

    Raises
    ------
    ValueError
        The plausible range leaves the allowed range.
    """
    if plausible is not None and ((lo is not None and plausible.lo < lo) or (hi is not None and plausible.hi > hi)):
        raise ValueError(f"plausible range {plausible} leaves the allowed range [{lo}, {hi}]")
    meta = {"spec": ParamSpec(description, source, lo, hi, unit, choices, read_only, nan_means, plausible)}
    if isinstance(default, list):
        return field(default_factory=lambda: list(default), metadata=meta)
    return field(default=default, metadata=meta)


def spec_of(f: dataclasses.Field) -> ParamSpec:
    """The :class:`ParamSpec` of a field made by :func:`param`."""
    return f.metadata["spec"]


def default_of(f: dataclasses.Field) -> Any:
    """A field's default value."""
    return f.default if f.default is not dataclasses.MISSING else f.default_factory()


def coerce(key: str, value: Any, default: Any) -> Any:
    """``value`` as the type of ``default``; raises naming ``key``."""
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
        raise ParameterError(f"{key} = {value!r} must be true or false")
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or float(value) != int(value):
            raise ParameterError(f"{key} = {value!r} must be an integer")
        return int(value)
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"{key} = {value!r} must be a number") from None
        # one NaN object, the default's (math.nan): dataclass equality compares fields by identity first
        return math.nan if math.isnan(value) else float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ParameterError(f"{key} = {value!r} must be a string")
        return value
    if isinstance(default, list):
        if not isinstance(value, (list, tuple)):
            raise ParameterError(f"{key} = {value!r} must be a list of numbers")
        try:
            return [float(v) for v in value]
        except (TypeError, ValueError):
            raise ParameterError(f"{key} = {value!r} must be a list of numbers") from None
    return value


def check(key: str, value: Any, spec: ParamSpec) -> None:
    """Check one value against its range or choices; raises naming ``key``."""
    if spec.choices and value not in spec.choices:
        raise ParameterError(f"{key} = {value!r} is not one of {', '.join(spec.choices)}")
    for v in value if isinstance(value, list) else [value]:
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            continue
        if math.isnan(v) and spec.nan_means:
            continue
        if not math.isfinite(v) or (spec.lo is not None and v < spec.lo) or (spec.hi is not None and v > spec.hi):
            raise ParameterError(f"{key} = {v!r} is outside the allowed range {spec.allowed()}")


def build(cls: type, data: Any, prefix: str = "") -> Any:
    """An instance of the :func:`param` dataclass ``cls`` from a mapping of its fields;
    missing keys take their defaults.

    Raises
    ------
    ParameterError
        ``data`` is not a mapping, holds an unknown key, or a value of the wrong type or out
        of range; the message names ``prefix`` + key.
    """
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ParameterError(f"{prefix.rstrip('.') or cls.__name__} must be a mapping of keys to values, "
                             f"got {data!r}")
    known = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ParameterError(f"unknown key {prefix}{unknown[0]} (allowed: {', '.join(sorted(known))})")
    values = {}
    for name, f in known.items():
        default = default_of(f)
        value = coerce(prefix + name, data[name], default) if name in data else default
        check(prefix + name, value, spec_of(f))
        values[name] = value
    return cls(**values)


def validate(instance: Any, prefix: str = "") -> None:
    """Check every field of a :func:`param` dataclass instance (for ``__post_init__``)."""
    for f in dataclasses.fields(instance):
        value = coerce(prefix + f.name, getattr(instance, f.name), default_of(f))
        check(prefix + f.name, value, spec_of(f))
