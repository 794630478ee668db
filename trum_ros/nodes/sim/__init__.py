"""The ``sim`` node: the motor model as a virtual actuator.

Interface (names relative to the node's namespace, ``/trum`` by default; SI units, REP-103):

==========================  ==============================  ===================================
name                        type                            meaning
==========================  ==============================  ===================================
``cmd/drive`` (sub)         std_msgs/Float64MultiArray      [V_A V, V_B V, phase of B rad,
                                                            frequency Hz]
``cmd/load`` (sub)          geometry_msgs/WrenchStamped     torque.z load, torque.x/y bias,
                                                            force.x/y lateral (force.z must be 0)
``rotor/pose``              geometry_msgs/PoseStamped       rotor body in ``trum_stator``
``rotor/twist``             geometry_msgs/TwistStamped      rotor velocity in ``trum_stator``
``joint_states``            sensor_msgs/JointState          ``trum_arm_joint``: θz, ωz, torque
``arm_tip/position``        geometry_msgs/PointStamped      arm tip in ``trum_stator``
``arm_tip/vibration``       geometry_msgs/Vector3Stamped    tip vibration about its quasi-static
                                                            deviation, frame ``trum_arm_tip``
``arm_tip/quasi_static``    geometry_msgs/Vector3Stamped    the quasi-static deviation (16 Hz
                                                            low-pass; z: the lift)
``arm_tip/waveform``        std_msgs/Float64MultiArray      every tip sample, batched (below)
``/diagnostics``            diagnostic_msgs/DiagnosticArray RTF, step times, power, counters
``/clock``                  rosgraph_msgs/Clock             sim time (``fast``, ``lockstep``)
``~/reset`` (srv)           std_srvs/Trigger                back to rest, drive 0 V, no load
``~/pause`` (srv)           std_srvs/SetBool                true pauses, false resumes
``~/step`` (srv)            std_srvs/Trigger                while paused: advance
                                                            ``step_periods`` control periods
==========================  ==============================  ===================================

The state topics carry the model sample at (or just after) each multiple of
``1 / publish_rate_Hz`` of sim time. ``arm_tip/waveform`` carries, once per control period,
every ``waveform_decimation``-th model sample of ``arm_tip_vibration_m`` (x across tracks,
y along the arm, z axial, m): data ``[sec, nanosec, dt, x0, y0, z0, x1, ...]`` with layout
dims ``[("samples", n, 3 n), ("xyz", 3, 3)]`` and ``data_offset`` 3 — the three leading
values are the stamp of the first sample (as ``builtin_interfaces/Time`` seconds and
nanoseconds) and the sample period in s; sample k lies ``k * dt`` after the first.

Stamps: in ``realtime`` the node's ROS time of the sample (sim time mapped onto the wall
clock; when the model falls behind by more than ``max_lag_s`` the mapping is moved on, counted
as an overrun and reported); in ``fast`` and ``lockstep`` the sim time itself, also
published on ``/clock`` after every control period (subscribers use ``use_sim_time``).

Timing (``timing``, read at start): ``realtime`` paces the model to the wall clock;
``fast`` runs as fast as it can; ``lockstep`` advances exactly one control period
(``control_period_s``) per ``cmd/drive`` message received (valid or not: a rejected command
steps with the last valid one in force), so the same config and command sequence give a
bit-identical ``record`` log.

The node's own parameters and the command limits ``limits.*`` are declared in
:mod:`trum_ros.nodes.sim.parameters`. Physics parameters (``spring.preload_N`` ...; see
:mod:`trum_ros.nodes.parameters`) are taken while the node is paused: the model is rebuilt
at the current sim time, from rest. While it runs they are refused, and the reason says to
pause first (``~/pause`` with ``data: true``; a reset does not allow it). ``~/reset`` keeps
the sim time running (logs and ``/clock`` stay monotonic): the motor is back at rest, 0 V,
no load.

Modules: :mod:`~trum_ros.nodes.sim.node` (the node: topics, services, parameters, commands),
:mod:`~trum_ros.nodes.sim.parameters` (its own parameters), :mod:`~trum_ros.nodes.sim.pacing`
(realtime pacing and stamps), :mod:`~trum_ros.nodes.sim.publisher` (the output topics),
:mod:`~trum_ros.nodes.sim.recorder` (the ``record`` log) and
:mod:`~trum_ros.nodes.sim.diagnostics` (period summaries and ``/diagnostics``).
"""

from trum_ros.nodes.sim.node import SimNode
from trum_ros.nodes.sim.parameters import parameter_overrides

__all__ = ["SimNode", "parameter_overrides"]
