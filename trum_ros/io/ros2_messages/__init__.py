"""ROS 2 messages without rclpy: their ``ros2msg`` schemas, type hashes and CDR encoders.

The MCAP logs of :mod:`trum_ros.io` follow the rosbag2 ``ros2`` profile. What rosbag2 takes
from an installed ROS 2 (Jazzy), :mod:`~trum_ros.io.ros2_messages.schemas` takes from the
rosbags type store: the ``.msg`` texts of the logged types (:data:`MSG_DEFINITIONS`), their
type-description hashes (:data:`TYPE_HASHES`) and the schema of a type with its dependencies
(:func:`schema_text`). Messages are serialised as XCDR1 little endian (``CDR_LE``), one at a
time by the ``encode_*`` functions of :mod:`~trum_ros.io.ros2_messages.cdr`, or many of one
fixed layout at once by the :class:`CdrTemplate` of
:mod:`~trum_ros.io.ros2_messages.template`.
"""

from trum_ros.io.ros2_messages.cdr import (
    ENCAPSULATION,
    Dimension,
    encode_clock,
    encode_diagnostic_array,
    encode_float64_multi_array,
    encode_joint_state,
    encode_point_stamped,
    encode_pose_stamped,
    encode_twist_stamped,
    encode_vector3_stamped,
    encode_wrench_stamped,
)
from trum_ros.io.ros2_messages.schemas import (
    CLOCK,
    DIAGNOSTIC_ARRAY,
    FLOAT64_MULTI_ARRAY,
    JOINT_STATE,
    LOGGED_TYPES,
    MSG_DEFINITIONS,
    STAMPED_FLOAT64_COUNTS,
    TYPE_HASHES,
    full_name,
    register_missing,
    schema_text,
)
from trum_ros.io.ros2_messages.template import (
    CdrTemplate,
    float64_multi_array_template,
    joint_state_template,
    stamped_template,
)

__all__ = [
    "CLOCK",
    "DIAGNOSTIC_ARRAY",
    "ENCAPSULATION",
    "FLOAT64_MULTI_ARRAY",
    "JOINT_STATE",
    "LOGGED_TYPES",
    "MSG_DEFINITIONS",
    "STAMPED_FLOAT64_COUNTS",
    "TYPE_HASHES",
    "CdrTemplate",
    "Dimension",
    "encode_clock",
    "encode_diagnostic_array",
    "encode_float64_multi_array",
    "encode_joint_state",
    "encode_point_stamped",
    "encode_pose_stamped",
    "encode_twist_stamped",
    "encode_vector3_stamped",
    "encode_wrench_stamped",
    "float64_multi_array_template",
    "full_name",
    "joint_state_template",
    "register_missing",
    "schema_text",
    "stamped_template",
]
