"""The operating points of an FRF measurement on a benchmark plant, and the measurement at one.

* ``held``: open loop, u = r about 0. The TRUM's drive is off between the excitation's
  pushes and friction holds the rotor; the VCM rests on its 90 Hz pivot spring.
* ``tracking``: the controller (the plant's default, :data:`DEFAULT_CONTROLLER`, or a named
  one) holds track 0 and r enters at u or at the PES; the sensitivity S is measured too.
* ``seeking``: open loop at a constant u (``speed_u``) plus r, the TRUM running at the
  steady speed that u commands (in the speed-source drive modes a fraction of the speed
  map's fastest).

The plant is :func:`~trum_ros.servo.benchmark_run.make_actuator`'s: the TRUM's averaged
model in the servo parameters' drive mode (amplitude, phase or frequency: which drive input
u moves), or the NSS benchmark's VCM, whose transfer function (:func:`reference`) the
measurement is checked against. The TRUM's output grid lies on the servo samples
(:func:`~trum_ros.servo.benchmark_run.sample_aligned`).
"""

from __future__ import annotations


import control

from trum_ros.model.parameter import ParameterError
from trum_ros.model.params import ModelParams
from trum_ros.servo.benchmark_run import DEFAULT_CONTROLLER, PLANTS, BenchmarkSetup, make_actuator
from trum_ros.servo.disturbances import Disturbances
from trum_ros.servo.frf import OPERATING_POINTS, FrequencyResponse, MultisineParams, measure
from trum_ros.servo.plugins import ControllerContext, load_controller
from trum_ros.servo.vcm_plant import vcm_plant_held_over_sample

#: the seeking point's default u: on the TRUM 1 % of the amplitude map's fastest, 3.4·10⁵
#: tracks/s of 75 nm (25 mm/s at the head, ≈ 8 V)
SEEK_SPEED_U = 0.01


def measure_point(setup: BenchmarkSetup, point: str, params: MultisineParams, inject: str = "u",
                  speed_u: float = SEEK_SPEED_U) -> FrequencyResponse:
    """The FRF of ``setup``'s plant at ``point`` (its controller, disturbances and seed are
    the setup's; its seeks are not used: the target stays on track 0).

    Raises
    ------
    ParameterError
        An unknown plant, point or controller, or an injection the point does not allow.
    """
    if setup.plant not in PLANTS:
        raise ParameterError(f"plant {setup.plant!r} is not one of {', '.join(PLANTS)}")
    if point not in OPERATING_POINTS:
        raise ParameterError(f"operating point {point!r}: one of {', '.join(OPERATING_POINTS)}")
    motor = setup.motor or ModelParams()
    controller, name = None, None
    if point == "tracking":
        name = setup.controller or DEFAULT_CONTROLLER[setup.plant]
        controller = load_controller(name, ControllerContext(setup.timing, setup.servo_params,
                                                             motor.drive.frequency_Hz))
    disturbances = None
    if setup.disturbances:
        def disturbances(samples: int) -> Disturbances:
            return Disturbances.nss(setup.disturbance_params, setup.timing, samples, setup.seed)
    frf = measure(make_actuator(setup), controller, setup.timing, params, inject,
                  speed_u if point == "seeking" else 0.0, disturbances)
    frf.info.update(plant=setup.plant, point=point, controller=name, disturbances=setup.disturbances)
    if setup.plant == "trum":
        frf.info.update(drive_mode=setup.servo_params.drive_mode, output_rate_Hz=motor.averaged.output_rate_Hz)
    return frf


def reference(setup: BenchmarkSetup) -> control.StateSpace | None:
    """The plant's analytic FRF at the servo rate from u held over a sample: the VCM's
    (the benchmark's transfer function), None for the TRUM."""
    return vcm_plant_held_over_sample(setup.vcm, setup.timing) if setup.plant == "vcm-nss" else None
