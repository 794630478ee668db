"""The ``sim`` node's own parameters (the physics ones are in :mod:`trum_ros.nodes.parameters`).

:class:`SimSettings` holds how the node runs; the command limits are the fields of
:class:`~trum_ros.model.api.CommandLimits`, declared as ``limits.<field>``. Both are
:func:`~trum_ros.model.parameter.param` dataclasses, so a value is checked against its
range or choices wherever it comes from (the command line, a launch file, ``ros2 param set``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from rclpy.parameter import Parameter

from trum_ros.model.api import CommandLimits
from trum_ros.model.parameter import build, param, validate
from trum_ros.model.runs import MODELS

TIMINGS = ("realtime", "fast", "lockstep")
LIMITS = "limits."
"""Prefix of the command-limit parameters."""


@dataclass(frozen=True)
class SimSettings:
    """How the ``sim`` node runs: its model, pacing, rates and log.

    Raises
    ------
    ParameterError
        A value outside its range or choices.
    """

    config: str = param(
        "", read_only=True, description="parameter YAML the model is built from (empty: the packaged "
                                        "hdd_pull_spring.yaml)",
        source="the packaged config, the full, commented default")
    model: str = param(
        "averaged", choices=MODELS,
        description="integrator: averaged (over the drive period) or resolved (the wave resolved, node by "
                    "node); a change rebuilds the model (while paused)",
        source="the averaged model is the one that keeps real time; resolved is the offline ground truth")
    timing: str = param(
        "realtime", choices=TIMINGS, read_only=True,
        description="realtime (paced to the wall clock), fast (as fast as it can, publishes /clock) or "
                    "lockstep (one control period per cmd/drive, publishes /clock)",
        source="a virtual actuator keeps the wall clock's pace")
    control_period_s: float = param(
        1e-3, 1e-5, 1.0, description="sim time advanced per model call (and per cmd/drive in lockstep)",
        source="a 1 kHz control loop, the period of the default publish rate")
    publish_rate_Hz: float = param(
        1000.0, 1.0, 1e5, description="rate (in sim time) of pose, twist, joint state and arm tip",
        source="a low-kHz message rate, which rclpy handles")
    diagnostics_rate_Hz: float = param(
        2.0, 1.0, 10.0, description="rate (wall clock) of /diagnostics",
        source="assumed: often enough for a status display, rare enough to cost nothing")
    waveform_decimation: int = param(
        1, 1, 1000, description="arm_tip/waveform carries every N-th model sample",
        source="every sample: the ultrasonic content needs at least 250 kHz")
    step_periods: int = param(
        1, 1, 1_000_000, description="control periods ~/step advances",
        source="one period: the finest step")
    command_timeout_s: float = param(
        0.0, 0.0, 1e6, description="drop the drive to 0 V after this much sim time without a valid cmd/drive "
                                   "(0: never)",
        source="off: a commanded drive stays in force until the next command")
    max_lag_s: float = param(
        0.1, 1e-3, 10.0, description="realtime: a lag behind the wall clock beyond this is given up "
                                     "(an overrun) instead of caught up",
        source="assumed: 100 default control periods; catching up a longer lag would run in a burst")
    record: str = param(
        "", read_only=True, description="MCAP log of every topic the node publishes and of the commands it "
                                        "receives and applies (empty: no log)",
        source="no log: a log is asked for (the trum sim demo asks for one)")
    record_samples: bool = param(
        False, read_only=True, description="the record log also holds every model sample on samples "
                                           "(about 134 MB per simulated second with the averaged model)",
        source="off: every sample costs about 330 B of log, and the demo's real-time factor halves "
               "(docs/recording.md)")

    controller: str = param(
        "", read_only=True,
        description="run this servo controller in the node's own loop at the NSS benchmark's 26.4 kHz (a built-in "
                    "name such as trum-pi, an entry point of trum_ros.controllers, or module:attr; set at start "
                    "only); targets on servo/target, samples on servo/samples; cmd/drive is then ignored",
        source="none: the drive comes from cmd/drive")
    servo_seed: int = param(1, 0, 2**31 - 1, read_only=True,
                            description="seed of the in-loop controller's disturbances",
                            source="the NSS benchmark's seeds 1-4 (one per source) come from it")
    servo_disturbances: bool = param(True, read_only=True,
                                     description="the in-loop controller's loop has the NSS runout, flutter, "
                                                 "sensor noise and force disturbance (false: none)",
                                     source="a drive has them (NSS/IEEJ HDD benchmark)")
    servo_seeks: list = param([], None, None, read_only=True,
                              description="scripted seeks (tracks) of the in-loop controller, one every "
                                          "servo_dwell_s; a servo/target message overrides the script",
                              source="none: track 0 until a target arrives")
    servo_dwell_s: float = param(5e-3, 1e-4, 10.0, read_only=True,
                                 description="sim time between the scripted seeks (the first at servo_dwell_s)",
                                 source="the sensed benchmark's dwell (trum servo --plant)")

    def __post_init__(self) -> None:
        validate(self)


def declarations() -> dict[str, dataclasses.Field]:
    """Every node parameter's name and :func:`~trum_ros.model.parameter.param` field: the
    settings, then ``limits.<field>``."""
    fields = {f.name: f for f in dataclasses.fields(SimSettings)}
    fields.update({LIMITS + f.name: f for f in dataclasses.fields(CommandLimits)})
    return fields


def read(cls: type, values: Mapping[str, Any], prefix: str = "") -> Any:
    """An instance of the :func:`~trum_ros.model.parameter.param` dataclass ``cls`` from the
    parameter values named ``prefix + field``.

    Raises
    ------
    ParameterError
        A value of the wrong type, out of range, or an inconsistent combination.
    """
    names = [f.name for f in dataclasses.fields(cls)]
    return build(cls, {name: values[prefix + name] for name in names if prefix + name in values}, prefix)


def parameter_overrides(values: dict[str, Any], physics: Sequence[Parameter] = ()) -> list[Parameter]:
    """Node parameter values (None: not given) plus physics overrides as ROS parameters."""
    return [Parameter(k, value=v) for k, v in values.items() if v is not None] + list(physics)
