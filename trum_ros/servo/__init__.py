"""Closed-loop HDD servo on the virtual TRUM actuator (ROS-free).

:mod:`~trum_ros.servo.controller` holds the track-seek and track-following controller and
the map from its effort to the TRUM's drive (amplitude, phase difference and its sign, drive
frequency); :mod:`~trum_ros.servo.metrics` the seek and track-following metrics;
:mod:`~trum_ros.servo.loop` runs the controller in-process against a model stepper.
"""
