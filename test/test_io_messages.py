"""Tests of trum_ros.io.ros2_messages: message definitions, schemas and CDR encoders."""

from __future__ import annotations

import importlib.metadata
import json
import os
import re
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from trum_ros.io import ros2_messages as rm

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


_PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring"})
_CONSTANT = re.compile(r"(\S+)\s+(\w+)\s*=\s*(.*)")


@cache
def _distributions() -> dict[str, list[str]]:
    return importlib.metadata.packages_distributions()


def _installed_msg_file(msgtype: str) -> Path:
    """The ``.msg`` file of an installed ROS 2 package: listed among the files of the Python
    distribution that installed the package (pip wheels, whatever the prefix), else in the
    share directory of an ament prefix (a sourced colcon or apt install)."""
    package, _, name = msgtype.split("/")
    relative = f"share/{package}/msg/{name}.msg"
    for distribution in _distributions().get(package, []):
        for file in importlib.metadata.distribution(distribution).files or ():
            if file.as_posix().endswith(relative):
                return Path(file.locate()).resolve()
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        if (Path(prefix) / relative).is_file():
            return Path(prefix) / relative
    pytest.skip(f"ROS 2 package {package} is not installed (no {relative} found)")


def _fields(text: str, package: str) -> list[str]:
    """The constants and fields of a ``.msg`` text, one ``type name`` or ``type NAME=value``
    each, with types as ``pkg/Type``, without comments, blank lines or field defaults (the
    rosbags type store does not carry defaults; they change neither CDR nor the hash)."""
    fields = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        if constant := _CONSTANT.fullmatch(line):
            fields.append("{} {}={}".format(*constant.groups()))
            continue
        typ, name, *_default = line.split()
        if typ.split("[")[0] not in _PRIMITIVES and "/" not in typ:
            typ = f"{package}/{typ}"
        fields.append(f"{typ} {name}")
    return fields


def _roundtrip(data: bytes, msgtype: str) -> object:
    """Decode with rosbags, check it re-serialises to the same bytes, return the message."""
    assert data[:4] == rm.ENCAPSULATION
    message = TYPESTORE.deserialize_cdr(data, msgtype)
    assert bytes(TYPESTORE.serialize_cdr(message, msgtype)) == data
    return message


def _stamp_ns(message: object) -> int:
    stamp = message.header.stamp
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _xyz(vector: object) -> list[float]:
    return [vector.x, vector.y, vector.z]


@pytest.mark.parametrize("msgtype", sorted(rm.MSG_DEFINITIONS))
def test_definitions_equal_installed_files(msgtype: str) -> None:
    path = _installed_msg_file(msgtype)
    package = msgtype.split("/")[0]
    assert _fields(rm.MSG_DEFINITIONS[msgtype], package) == _fields(path.read_text(), package)
    info = json.loads(path.with_suffix(".json").read_text())
    assert info["type_hashes"][0] == {"type_name": msgtype, "hash_string": rm.TYPE_HASHES[msgtype]}


@pytest.mark.parametrize("msgtype", rm.LOGGED_TYPES)
def test_schemas_equal_installed_files(msgtype: str) -> None:
    """Every definition in a logged type's MCAP schema is that of the installed package."""
    sections = rm.schema_text(msgtype).split("\n" + "=" * 80 + "\n")
    named = [(msgtype, sections[0])]
    for section in sections[1:]:
        header, text = section.split("\n", 1)
        package, name = header.removeprefix("MSG: ").split("/")
        named.append((f"{package}/msg/{name}", text))
    for name, text in named:
        package = name.split("/")[0]
        installed = _installed_msg_file(name).read_text()
        assert _fields(text, package) == _fields(installed, package), name


@pytest.mark.parametrize("msgtype", sorted(rm.MSG_DEFINITIONS))
def test_schema_text_parses_to_the_jazzy_type(msgtype: str) -> None:
    types = get_types_from_msg(rm.schema_text(msgtype), msgtype)
    for name, fields in types.items():
        assert fields == TYPESTORE.fielddefs[name]
    assert rm.TYPE_HASHES[msgtype] == TYPESTORE.hash_rihs01(msgtype)


def test_schema_text_follows_rosbag2_layout() -> None:
    text = rm.schema_text("geometry_msgs/PoseStamped")
    assert text == rm.schema_text("geometry_msgs/msg/PoseStamped")
    sections = text.split("\n" + "=" * 80 + "\n")
    assert sections[0] == rm.MSG_DEFINITIONS["geometry_msgs/msg/PoseStamped"]
    names = [section.split("\n", 1)[0] for section in sections[1:]]
    assert names == ["MSG: geometry_msgs/Pose", "MSG: geometry_msgs/Point",
                     "MSG: geometry_msgs/Quaternion", "MSG: std_msgs/Header",
                     "MSG: builtin_interfaces/Time"]
    for section, name in zip(sections[1:], names):
        package, typename = name[len("MSG: "):].split("/")
        assert section.split("\n", 1)[1] == rm.MSG_DEFINITIONS[f"{package}/msg/{typename}"]
    assert rm.schema_text("rosgraph_msgs/msg/Clock").count("MSG: ") == 1


def test_schema_text_rejects_unknown_types() -> None:
    with pytest.raises(KeyError, match="no_such_msgs/msg/Odometry"):
        rm.schema_text("no_such_msgs/msg/Odometry")
    with pytest.raises(ValueError):
        rm.full_name("Odometry")


def test_any_jazzy_type_has_a_schema_from_the_type_store() -> None:
    odometry = rm.schema_text("nav_msgs/msg/Odometry")
    assert odometry.startswith("std_msgs/Header header\n")
    assert "MSG: geometry_msgs/PoseWithCovariance" in odometry and "MSG: builtin_interfaces/Time" in odometry


def test_a_type_outside_the_type_store_is_added_with_its_missing_dependencies() -> None:
    texts = {"trum_test_msgs/msg/Outer": "std_msgs/Header header\nInner[] inner\nfloat64 gain\n",
             "trum_test_msgs/msg/Inner": "int32 count\n"}
    read = []

    def read_definition(name: str) -> str:
        read.append(name)
        return texts[name]

    rm.register_missing("trum_test_msgs/Outer", read_definition)
    assert sorted(read) == sorted(texts)  # std_msgs/Header comes from the store
    sections = rm.schema_text("trum_test_msgs/msg/Outer").split("\n" + "=" * 80 + "\n")
    assert [section.split("\n", 1)[0] for section in sections[1:]] == [
        "MSG: std_msgs/Header", "MSG: builtin_interfaces/Time", "MSG: trum_test_msgs/Inner"]
    assert sections[-1].split("\n", 1)[1].strip() == "int32 count"
    rm.register_missing("trum_test_msgs/msg/Outer", read_definition)  # already there: nothing read
    assert len(read) == 2
    with pytest.raises(ValueError, match="does not parse"):
        rm.register_missing("trum_test_msgs/msg/Broken", lambda name: "float64[ broken\n")


def test_pose_stamped() -> None:
    data = rm.encode_pose_stamped(3_250_000_001, "trum_stator", (1.0, -2.0, 3.5),
                                  np.array([0.1, 0.2, 0.3, 0.9]))
    message = _roundtrip(data, "geometry_msgs/msg/PoseStamped")
    assert _stamp_ns(message) == 3_250_000_001
    assert message.header.frame_id == "trum_stator"
    assert _xyz(message.pose.position) == [1.0, -2.0, 3.5]
    orientation = message.pose.orientation
    assert [orientation.x, orientation.y, orientation.z, orientation.w] == [0.1, 0.2, 0.3, 0.9]


@pytest.mark.parametrize(("encode", "msgtype", "attrs"), [
    (rm.encode_twist_stamped, "geometry_msgs/msg/TwistStamped",
     ("twist.linear", "twist.angular")),
    (rm.encode_wrench_stamped, "geometry_msgs/msg/WrenchStamped",
     ("wrench.force", "wrench.torque")),
    (rm.encode_point_stamped, "geometry_msgs/msg/PointStamped", ("point",)),
    (rm.encode_vector3_stamped, "geometry_msgs/msg/Vector3Stamped", ("vector",)),
])
def test_stamped_vectors(encode, msgtype: str, attrs: tuple[str, ...]) -> None:
    vectors = [np.array([0.5, -1.25, 2.0]) * (k + 1) for k in range(len(attrs))]
    for frame in ("", "a", "trum_arm_tip"):  # every string padding before the doubles
        message = _roundtrip(encode(7, frame, *vectors), msgtype)
        assert _stamp_ns(message) == 7
        assert message.header.frame_id == frame
        for attr, vector in zip(attrs, vectors):
            value = message
            for part in attr.split("."):
                value = getattr(value, part)
            assert _xyz(value) == vector.tolist()


def test_joint_state() -> None:
    data = rm.encode_joint_state(12, ["trum_arm_joint", "b"], [0.5, 1.5], [2.0, 3.0], [])
    message = _roundtrip(data, "sensor_msgs/msg/JointState")
    assert _stamp_ns(message) == 12
    assert message.name == ["trum_arm_joint", "b"]
    assert message.position.tolist() == [0.5, 1.5]
    assert message.velocity.tolist() == [2.0, 3.0]
    assert message.effort.size == 0


def test_float64_multi_array() -> None:
    data = np.arange(12.0).reshape(4, 3) / 7.0
    dims = [("samples", 4, 12), ("xyz", 3, 3)]
    message = _roundtrip(rm.encode_float64_multi_array(data, dims, data_offset=2),
                         "std_msgs/msg/Float64MultiArray")
    assert [(d.label, d.size, d.stride) for d in message.layout.dim] == dims
    assert message.layout.data_offset == 2
    assert np.array_equal(message.data, data.ravel())
    empty = _roundtrip(rm.encode_float64_multi_array([], []), "std_msgs/msg/Float64MultiArray")
    assert empty.data.size == 0 and not empty.layout.dim


def test_clock_and_negative_stamps() -> None:
    message = _roundtrip(rm.encode_clock(-1_700_000_000), "rosgraph_msgs/msg/Clock")
    assert (message.clock.sec, message.clock.nanosec) == (-2, 300_000_000)
    with pytest.raises(ValueError, match="builtin_interfaces/Time"):
        rm.encode_clock(2**31 * 1_000_000_000)


def test_diagnostic_array() -> None:
    statuses = [
        {"level": 1, "name": "trum/stator", "message": "hot", "hardware_id": "sim",
         "values": {"temperature_K": "350.0", "mode": "B"}},
        {"level": 0, "name": "trum/rotor"},
    ]
    message = _roundtrip(rm.encode_diagnostic_array(99, statuses, frame_id="f"),
                         "diagnostic_msgs/msg/DiagnosticArray")
    assert _stamp_ns(message) == 99 and message.header.frame_id == "f"
    first, second = message.status
    assert (first.level, first.name, first.message, first.hardware_id) == (
        1, "trum/stator", "hot", "sim")
    assert {kv.key: kv.value for kv in first.values} == statuses[0]["values"]
    assert (second.level, second.name, second.message, second.values) == (
        0, "trum/rotor", "", [])


def test_wrong_vector_length_raises() -> None:
    with pytest.raises(ValueError, match="quaternion_xyzw"):
        rm.encode_pose_stamped(0, "f", [0, 0, 0], [0, 0, 1])


def test_templates_match_the_encoders() -> None:
    rng = np.random.default_rng(1)
    stamps = np.array([0, 1, 999_999_999, 1_000_000_000, 123_456_789_012])
    pose = rng.normal(size=(5, 7))
    template = rm.stamped_template("geometry_msgs/msg/PoseStamped", "trum_stator")
    expected = [rm.encode_pose_stamped(s, "trum_stator", v[:3], v[3:])
                for s, v in zip(stamps, pose)]
    assert template.encode_many(pose, stamps) == expected
    assert np.array_equal(template.decode_many(expected), pose)
    assert rm.CdrTemplate.from_message("geometry_msgs/PoseStamped", expected[0]).blocks == (
        template.blocks)

    joints = rng.normal(size=(5, 3))
    template = rm.joint_state_template(["trum_arm_joint"])
    expected = [rm.encode_joint_state(s, ["trum_arm_joint"], *v) for s, v in zip(stamps, joints)]
    assert template.encode_many(joints, stamps) == expected
    parsed = rm.CdrTemplate.from_message("sensor_msgs/msg/JointState", expected[0])
    assert parsed.strings == ("", "trum_arm_joint") and parsed.width == 3
    assert np.array_equal(parsed.decode_many(expected), joints)

    data = rng.normal(size=(5, 6))
    dims = [("samples", 2, 6), ("xyz", 3, 3)]
    template = rm.float64_multi_array_template(6, dims)
    expected = [rm.encode_float64_multi_array(row, dims) for row in data]
    assert template.encode_many(data) == expected
    assert np.array_equal(template.decode_many(expected), data)


def test_template_rejects_other_layouts() -> None:
    template = rm.stamped_template("geometry_msgs/msg/PointStamped", "a")
    other_frame = rm.encode_point_stamped(0, "b", [1, 2, 3])
    with pytest.raises(ValueError, match="layout"):
        template.decode_many([other_frame])
    with pytest.raises(ValueError, match="length"):
        template.decode_many([rm.encode_point_stamped(0, "abcdefghij", [1, 2, 3])])
    with pytest.raises(ValueError, match="shape"):
        template.encode_many(np.zeros((2, 4)), [0, 1])
    with pytest.raises(ValueError, match="stamps_ns"):
        template.encode_many(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="trailing"):
        rm.CdrTemplate.from_message("geometry_msgs/msg/PointStamped", other_frame + b"\0")


def test_one_message_encodes_as_a_row_of_many() -> None:
    """The single-message path of encode_many (the sim node's per-period case) writes the
    same bytes as the array path."""
    template = rm.stamped_template("geometry_msgs/msg/PoseStamped", "trum_stator")
    values = np.arange(21.0).reshape(3, 7) * 0.5
    stamps = np.array([1_500_000_000, 2_000_000_001, 3])
    many = template.encode_many(values, stamps)
    assert [template.encode_many(values[k:k + 1], stamps[k:k + 1])[0] for k in range(3)] == many
