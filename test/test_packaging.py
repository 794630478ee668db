"""Packaging tests: colcon (ament_python) layout and a ROS-free pip install.

Both tests work on a copy of the package in a temporary directory, so the
source tree is never written to.
"""

from __future__ import annotations

import importlib.util
import json
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import textwrap
import time

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
PACKAGE = 'trum_ros'
CONFIG_NAME = 'hdd_pull_spring.yaml'

# What a checkout of the package holds (tracked-style files only).
PACKAGE_FILES = [
    'package.xml', 'setup.py', 'setup.cfg', 'MANIFEST.in',
    'requirements.txt', 'requirements-test.txt', 'README.md',
]
PACKAGE_DIRS = ['resource', PACKAGE, 'config', 'launch']
LAUNCH_NAME = 'sim.launch.py'
# The console scripts setup.py declares: `trum`, then the `ros2 run trum_ros NAME` nodes.
EXECUTABLES = ('trum', 'sim', 'record', 'replay', 'servo')
IGNORE = shutil.ignore_patterns(
    '__pycache__', '*.pyc', '*.egg-info', 'build', 'install', 'log',
    '.pytest_cache', '_config')

# Variables of a sourced ROS / colcon environment that must not leak in.
LEAKY_ENV = [
    'PYTHONPATH', 'PYTHONHOME', 'PYTHONSTARTUP', 'VIRTUAL_ENV',
    'AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH', 'CMAKE_PREFIX_PATH',
    'COLCON_CURRENT_PREFIX', 'ROS_DISTRO', 'ROS_VERSION',
    'ROS_PYTHON_VERSION', 'PIP_REQUIRE_VIRTUALENV', 'PIP_USER',
]

def _clean_env(**extra: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in LEAKY_ENV}
    env['PYTHONDONTWRITEBYTECODE'] = '1'
    env.update(extra)
    return env


def _run(cmd, *, timeout: float, **kwargs) -> subprocess.CompletedProcess:
    """Run `cmd`, capturing output; never raises on a non-zero exit."""
    return subprocess.run(
        [str(c) for c in cmd], stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True, timeout=timeout, **kwargs)


def _explain(proc: subprocess.CompletedProcess) -> str:
    tail = proc.stdout[-8000:] if proc.stdout else ''
    return f'command {proc.args!r} exited {proc.returncode}:\n{tail}'


def _copy_package(dest: Path) -> Path:
    """Copy the package's source files to `dest` and return `dest`."""
    dest.mkdir(parents=True)
    for name in PACKAGE_FILES:
        shutil.copy2(REPO_ROOT / name, dest / name)
    for name in PACKAGE_DIRS:
        shutil.copytree(REPO_ROOT / name, dest / name, ignore=IGNORE)
    return dest


def _site_packages(prefix: Path) -> Path:
    found = sorted(prefix.glob('lib/python3*/site-packages'))
    assert found, f'no lib/python3*/site-packages under {prefix}'
    return found[0]


@pytest.mark.slow
def test_colcon_build_ament_layout(tmp_path):
    """``colcon build`` gives the ament layout ``ros2 run`` relies on."""
    if importlib.util.find_spec('colcon_core') is None:
        pytest.skip('colcon is not importable in this interpreter '
                    '(pip install -e ".[test]" provides colcon-core)')
    colcon = Path(sys.executable).parent / 'colcon'
    assert colcon.is_file(), (
        f'colcon_core is importable but {colcon} does not exist')

    ws = tmp_path / 'ws'
    _copy_package(ws / 'src' / PACKAGE)
    env = _clean_env(
        COLCON_HOME=str(tmp_path / 'colcon_home'),
        PATH=str(Path(sys.executable).parent) + os.pathsep
        + os.environ.get('PATH', ''))
    proc = _run(
        [colcon, '--log-base', ws / 'log', 'build',
         '--base-paths', 'src', '--build-base', 'build',
         '--install-base', 'install',
         '--event-handlers', 'console_direct+'],
        cwd=ws, env=env, timeout=600)
    assert proc.returncode == 0, _explain(proc)

    prefix = ws / 'install' / PACKAGE
    lib = prefix / 'lib' / PACKAGE
    for name in EXECUTABLES:
        assert (lib / name).is_file(), f'{lib / name} missing'
        assert os.access(lib / name, os.X_OK), f'{lib / name} is not executable'
    marker = prefix / 'share/ament_index/resource_index/packages' / PACKAGE
    assert marker.is_file(), f'{marker} missing'
    share = prefix / 'share' / PACKAGE
    assert (share / 'package.xml').is_file()
    assert (share / 'config' / CONFIG_NAME).is_file()
    assert (share / 'launch' / LAUNCH_NAME).is_file(), 'the launch file is not where ros2 launch looks'
    site = _site_packages(prefix)
    assert (site / PACKAGE / '_config' / CONFIG_NAME).is_file(), (
        'configs are not installed as package data')

    run_env = _clean_env(AMENT_PREFIX_PATH=str(prefix), PYTHONPATH=str(site))
    probe = textwrap.dedent(f'''\
        import json
        from ament_index_python.packages import (
            get_package_share_directory, get_packages_with_prefixes)
        import {PACKAGE}
        from {PACKAGE} import resources
        print(json.dumps({{
            'share': get_package_share_directory('{PACKAGE}'),
            'prefixes': get_packages_with_prefixes(),
            'module': {PACKAGE}.__file__,
            'config': str(resources.config_path('{CONFIG_NAME}')),
        }}))
        ''')
    proc = _run([sys.executable, '-c', probe], cwd=tmp_path, env=run_env,
                timeout=120)
    assert proc.returncode == 0, _explain(proc)
    found = json.loads(proc.stdout.strip().splitlines()[-1])
    assert Path(found['share']).resolve() == share.resolve()
    assert PACKAGE in found['prefixes'], found['prefixes']
    assert Path(found['prefixes'][PACKAGE]).resolve() == prefix.resolve()
    assert Path(found['module']).resolve().is_relative_to(prefix.resolve())
    assert Path(found['config']).resolve() == (
        share / 'config' / CONFIG_NAME).resolve()

    proc = _run([lib / 'trum', '--help'], cwd=tmp_path, env=run_env, timeout=300)
    assert proc.returncode == 0 and 'usage: trum' in proc.stdout, _explain(proc)
    _check_node_executables(lib, tmp_path, run_env)


def _check_node_executables(lib: Path, tmp_path: Path, env: dict) -> None:
    """The ``ros2 run`` executables in lib/trum_ros/ print their help and start as ROS 2 nodes."""
    if importlib.util.find_spec('rclpy') is None:
        pytest.skip('rclpy is not importable: the node executables cannot start')
    env = dict(env, ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', str(1 + (os.getpid() + 7) % 200)),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    for name in EXECUTABLES[1:]:
        proc = _run([lib / name, '--help'], cwd=tmp_path, env=env, timeout=300)
        assert proc.returncode == 0 and f'usage: {name}' in proc.stdout, _explain(proc)
    log = tmp_path / 'started.mcap'
    proc = _run([lib / 'record', '--duration', '1', '-o', log], cwd=tmp_path, env=env, timeout=300)
    assert proc.returncode == 0 and log.is_file(), _explain(proc)
    proc = _run([lib / 'replay', log], cwd=tmp_path, env=env, timeout=300)
    assert proc.returncode == 0, _explain(proc)
    sim = subprocess.Popen(
        [str(lib / 'sim'), '--timing', 'fast', '--ros-args', '-p', 'model:=resolved',
         '-p', 'contact.nodes_per_tooth:=2', '-p', 'contact.nodes_radial:=1'],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        for line in sim.stdout:
            if 'idle at 0 V' in line:
                break
        time.sleep(2.0)  # running
        assert sim.poll() is None, 'sim exited by itself'
        sim.send_signal(signal.SIGINT)
        out, _ = sim.communicate(timeout=120)
    finally:
        sim.kill()
    assert sim.returncode == 0, out


@pytest.mark.slow
def test_pip_install_fresh_venv(tmp_path):
    """A wheel install into a bare venv works with no ROS at all."""
    src = _copy_package(tmp_path / 'src' / PACKAGE)
    venv = tmp_path / 'venv'
    proc = _run([sys.executable, '-m', 'venv', venv], env=_clean_env(),
                timeout=300)
    assert proc.returncode == 0, _explain(proc)
    bindir = venv / 'bin'
    python = bindir / 'python'
    env = _clean_env(
        VIRTUAL_ENV=str(venv),
        PATH=str(bindir) + os.pathsep + os.environ.get('PATH', ''))

    proc = _run([python, '-m', 'pip', 'install', '--disable-pip-version-check',
                 src], cwd=tmp_path, env=env, timeout=1500)
    assert proc.returncode == 0, _explain(proc)

    # Run from an empty directory so the source copy cannot be imported.
    elsewhere = tmp_path / 'elsewhere'
    elsewhere.mkdir()
    probe = textwrap.dedent(f'''\
        import importlib.util, json, sys
        import {PACKAGE}.model
        from {PACKAGE} import resources
        print(json.dumps({{
            'rclpy_importable': importlib.util.find_spec('rclpy') is not None,
            'rclpy_loaded': 'rclpy' in sys.modules,
            'module': {PACKAGE}.__file__,
            'config': str(resources.config_path('{CONFIG_NAME}')),
        }}))
        ''')
    proc = _run([python, '-c', probe], cwd=elsewhere, env=env, timeout=300)
    assert proc.returncode == 0, _explain(proc)
    found = json.loads(proc.stdout.strip().splitlines()[-1])
    assert not found['rclpy_importable'], 'rclpy leaked into the fresh venv'
    assert not found['rclpy_loaded']
    venv_real = venv.resolve()
    assert Path(found['module']).resolve().is_relative_to(venv_real), found
    config = Path(found['config']).resolve()
    assert config.is_relative_to(venv_real), (
        f'config found outside the venv: {config}')
    assert config.is_file()
    assert config.read_bytes() == (src / 'config' / CONFIG_NAME).read_bytes()

    trum = bindir / 'trum'
    assert trum.is_file(), f'{trum} missing'
    proc = _run([trum, '--help'], cwd=elsewhere, env=env, timeout=300)
    assert proc.returncode == 0, _explain(proc)


def test_resources_search_order(tmp_path, monkeypatch):
    """config_path() prefers the ament share, then package data, then src."""
    from trum_ros import resources

    ament, data, src = (tmp_path / n for n in ('ament', 'data', 'src'))
    for directory in (ament, data, src):
        directory.mkdir()
    (src / 'a.yaml').write_text('where: src\n')
    (src / 'b.yaml').write_text('where: src\n')
    (data / 'a.yaml').write_text('where: data\n')
    (ament / 'a.yaml').write_text('where: ament\n')
    monkeypatch.setattr(resources, '_ament_config_dir', lambda: ament)
    monkeypatch.setattr(resources, '_package_data_config_dir', lambda: data)
    monkeypatch.setattr(resources, '_source_tree_config_dir', lambda: src)

    assert resources.config_dir() == ament
    assert resources.config_path('a.yaml') == ament / 'a.yaml'
    assert resources.config_path('b.yaml') == src / 'b.yaml'
    monkeypatch.setattr(resources, '_ament_config_dir', lambda: None)
    assert resources.config_dir() == data
    assert resources.config_path('a.yaml') == data / 'a.yaml'
    with pytest.raises(FileNotFoundError, match='missing.yaml'):
        resources.config_path('missing.yaml')
    for bad in ('', '../a.yaml', str(src / 'a.yaml')):
        with pytest.raises(ValueError):
            resources.config_path(bad)


def test_resources_in_source_checkout():
    """From a checkout, the source tree's config/ is a search candidate."""
    from trum_ros import resources

    if Path(resources.__file__).resolve().parents[1] != REPO_ROOT:
        pytest.skip(f'trum_ros imported from {resources.__file__}, '
                    'not from this checkout')
    candidates = resources.candidate_config_dirs()
    assert (REPO_ROOT / 'config').resolve() in [
        path.resolve() for path in candidates]
