"""The sim node and a record node: ``ros2 launch trum_ros sim.launch.py``.

Examples::

    ros2 launch trum_ros sim.launch.py
    ros2 launch trum_ros sim.launch.py model:=resolved timing:=fast log:=runs/session.mcap
    ros2 launch trum_ros sim.launch.py record:=runs/sim.mcap namespace:=trum2
    ros2 launch trum_ros sim.launch.py --show-args

Ctrl-C stops both; each finishes its log and exits 0.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

#: name -> (default, description)
ARGUMENTS = {
    "config": ("", "parameter YAML the model is built from (empty: the packaged hdd_pull_spring.yaml)"),
    "model": ("averaged", "integrator: averaged or resolved"),
    "timing": ("realtime", "pacing: realtime, fast or lockstep"),
    "record": ("", "the sim's own log of every topic it publishes, an MCAP file (empty: none)"),
    "log": ("", "the record node's MCAP log of the namespace's topics, /diagnostics and /clock "
                "(empty: runs/record_<UTC time>.mcap)"),
    "namespace": ("trum", "namespace of both nodes and of the sim's topics (no leading slash)"),
}
#: the arguments that are the sim node's parameters of the same name
SIM_PARAMETERS = ("config", "model", "timing", "record")


def generate_launch_description() -> LaunchDescription:
    """The declared arguments, the sim node and the record node."""
    arguments = [DeclareLaunchArgument(name, default_value=default, description=description)
                 for name, (default, description) in ARGUMENTS.items()]
    namespace = LaunchConfiguration("namespace")
    sim = Node(
        package="trum_ros", executable="sim", name="sim", namespace=namespace, output="screen",
        parameters=[{name: ParameterValue(LaunchConfiguration(name), value_type=str)
                     for name in SIM_PARAMETERS}])
    record = Node(
        package="trum_ros", executable="record", name="record", namespace=namespace, output="screen",
        # (one word: an empty log stays "--output=", the record node's default name)
        arguments=[["--output=", LaunchConfiguration("log")], ["/", namespace], "/diagnostics", "/clock"])
    return LaunchDescription([*arguments, sim, record])
