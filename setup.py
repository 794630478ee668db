"""Build script of the ``trum_ros`` ament_python package.

The same ``setup.py`` serves three ways of installing:

* ``colcon build`` (ROS 2 workspace): the ament index marker, ``package.xml``,
  the YAML configs and the launch files go to ``share/`` via ``data_files``; console scripts go
  to ``lib/trum_ros/`` (see ``setup.cfg``).
* ``pip install .`` (wheel, no ROS): the canonical YAMLs in the top-level
  ``config/`` folder are also shipped *inside* the package as
  ``trum_ros/_config/*.yaml`` by mapping the (source-less) sub-package
  ``trum_ros._config`` onto ``config/`` with ``package_dir``.
* ``pip install -e .`` (development): the configs are read straight from the
  source tree's ``config/`` folder.

:mod:`trum_ros.resources` finds the configs in any of these layouts.
"""

from glob import glob
import os

from setuptools import find_packages
from setuptools import setup

PACKAGE_NAME = 'trum_ros'

# Real directory of this file, even when colcon --symlink-install runs a
# symlink to it from the build folder.
HERE = os.path.dirname(os.path.realpath(__file__))


def read_requirements(name):
    """Return the requirement lines of a requirements file next to setup.py.

    Parameters
    ----------
    name : str
        File name, relative to the directory of ``setup.py``.

    Returns
    -------
    list of str
        Requirement specifiers, without comments and blank lines.
    """
    requirements = []
    with open(os.path.join(HERE, name), encoding='utf-8') as handle:
        for line in handle:
            line = line.split('#', 1)[0].strip()
            if line:
                requirements.append(line)
    return requirements


def read_long_description():
    """Return README.md's text, or an empty string if there is none."""
    path = os.path.join(HERE, 'README.md')
    if not os.path.isfile(path):
        return ''
    with open(path, encoding='utf-8') as handle:
        return handle.read()


# Relative paths on purpose: setuptools and colcon require data_files sources
# and package_dir values relative to the directory setup.py runs in.
CONFIG_FILES = sorted(glob('config/*.yaml'))
LAUNCH_FILES = sorted(glob('launch/*.launch.py'))

setup(
    name=PACKAGE_NAME,
    version='0.1.0',
    description=(
        'Virtual travelling-wave ultrasonic motor (TRUM) HDD actuator: '
        'thesis model, real-time ROS 2 node, MCAP logs'),
    long_description=read_long_description(),
    long_description_content_type='text/markdown',
    maintainer='trum_ros developers',
    maintainer_email='dev@trum-ros.local',
    license='Apache-2.0',
    python_requires='>=3.10',
    packages=(
        find_packages(exclude=['test', 'test.*'])
        + [PACKAGE_NAME + '._config']),
    # Ship config/*.yaml inside the package as trum_ros/_config/*.yaml.
    package_dir={PACKAGE_NAME + '._config': 'config'},
    package_data={PACKAGE_NAME + '._config': ['*.yaml'], PACKAGE_NAME + '.servo': ['data/*.txt', 'data/*.json']},
    include_package_data=False,
    data_files=[
        ('share/ament_index/resource_index/packages',
            ['resource/' + PACKAGE_NAME]),
        ('share/' + PACKAGE_NAME, ['package.xml']),
        ('share/' + PACKAGE_NAME + '/config', CONFIG_FILES),
        ('share/' + PACKAGE_NAME + '/launch', LAUNCH_FILES),
    ],
    install_requires=read_requirements('requirements.txt'),
    extras_require={
        'test': read_requirements('requirements-test.txt'),
        'ros': [
            'ros-jazzy-rclpy[fastrtps]>=7,<8',
            'ros-jazzy-common-interfaces>=5,<6',
        ],
    },
    zip_safe=False,
    entry_points={
        'console_scripts': [
            'trum = trum_ros.cli:main',
            'sim = trum_ros.cli.ros_entry:sim',
            'record = trum_ros.cli.ros_entry:record',
            'replay = trum_ros.cli.ros_entry:replay',
            'servo = trum_ros.cli.ros_entry:servo',
        ],
        # controllers by name for `trum servo --controller` and the plug-in loader
        'trum_ros.controllers': [
            'nss-pid = trum_ros.servo.plugins:nss_pid',
            'ptos = trum_ros.servo.plugins:PtosController',
            'trum-pi = trum_ros.servo.plugins:trum_pi',
        ],
    },
)
