"""Both steppers against the Stepper protocol of trum_ros.model.api, and their kernels
compiled once: chunks of other lengths and other commands reuse the same machine code."""

import inspect
import math

import pytest

from conftest import params
from trum_ros.model.api import DriveCommand, LoadCommand, Stepper
from trum_ros.model.averaged.contact import rhs_averaged
from trum_ros.model.averaged.rosenbrock import integrate_averaged
from trum_ros.model.averaged.samples import rebuild_samples
from trum_ros.model.outputs import output_columns
from trum_ros.model.resolved.rk4 import integrate_rk4
from trum_ros.model.runs import MODELS, stepper_class

METHODS = ("set_drive", "set_load", "advance", "reset")
#: the jitted functions each stepper calls from Python (what they call compiles into them)
KERNELS = {"resolved": (integrate_rk4, output_columns),
           "averaged": (rhs_averaged, integrate_averaged, rebuild_samples)}


@pytest.mark.parametrize("model", MODELS)
def test_stepper_satisfies_the_protocol(model):
    stepper = stepper_class(model)(params())
    assert isinstance(stepper, Stepper)
    assert stepper.model == model
    assert isinstance(inspect.getattr_static(type(stepper), "sample_period_s"), property)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("model", MODELS)
def test_stepper_methods_have_the_protocol_signatures(model, method):
    ours = inspect.signature(getattr(stepper_class(model), method), eval_str=True)
    protocol = inspect.signature(getattr(Stepper, method), eval_str=True)
    assert ours == protocol


@pytest.mark.parametrize("model", MODELS)
def test_chunks_reuse_the_compiled_kernels(model):
    """After the first chunk, chunks of other lengths under other commands add no
    signature to any kernel (numba would compile it again)."""
    stepper = stepper_class(model)(params())
    stepper.advance(1e-4)
    compiled = {kernel: len(kernel.signatures) for kernel in KERNELS[model]}
    assert all(count >= 1 for count in compiled.values())
    for duration_s, drive, load in ((3e-5, DriveCommand(40.0, 50.0, math.pi / 2, 122e3), LoadCommand()),
                                    (2e-4, DriveCommand(30.0, 30.0, -1.2, 120e3), LoadCommand(torque_z_Nm=-2e-4))):
        stepper.set_drive(drive)
        stepper.set_load(load)
        stepper.advance(duration_s)
    stepper.reset()
    stepper.advance(5e-5)
    assert {kernel: len(kernel.signatures) for kernel in KERNELS[model]} == compiled


@pytest.mark.parametrize("model", MODELS)
def test_the_model_clock_keeps_the_callers_over_many_short_chunks(model):
    """A servo advances the model by hold periods that are no whole number of output
    samples: however many chunks, the model's clock stays within half a sample of the
    time asked for (ending each chunk on the sample below, the resolved stepper would
    lose 1.8 % of a servo's time at 144 steps per period and 7.9 % at 36)."""
    stepper = stepper_class(model)(params())
    hold_s = 1.0 / 52800.0
    for k in range(1, 41):
        stepper.advance(hold_s)
        assert abs(stepper.t_s - k * hold_s) <= 0.5 * stepper.sample_period_s * (1.0 + 1e-9), k
