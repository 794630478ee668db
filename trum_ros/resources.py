"""Locate the YAML configuration files shipped with ``trum_ros``.

The canonical configs live in the source tree's top-level ``config/`` folder.
Depending on how the package was installed they are found in one of these
places, searched in this order:

1. the ament index share directory,
   ``get_package_share_directory('trum_ros')/config``, when
   ``ament_index_python`` is importable and the package is registered in the
   index (a colcon workspace that was sourced, or ``AMENT_PREFIX_PATH`` set);
2. the package data installed with the Python package,
   ``<site-packages>/trum_ros/_config`` (``pip install .``, a wheel, or a
   non-symlink ``colcon build``);
3. the source tree's ``config/`` folder next to ``setup.py`` and
   ``package.xml`` (``pip install -e .`` or ``colcon build --symlink-install``).

The module needs neither ROS nor any third-party package.
"""

from __future__ import annotations

from pathlib import Path
from typing import List

__all__ = ['PACKAGE_NAME', 'candidate_config_dirs', 'config_dir', 'config_path']

#: Name of the package in the ament index and on PyPI.
PACKAGE_NAME = 'trum_ros'

_PACKAGE_ROOT = Path(__file__).resolve().parent


def _ament_config_dir() -> Path | None:
    """Return ``<share>/trum_ros/config`` from the ament index, if any.

    Returns
    -------
    pathlib.Path or None
        The directory, or ``None`` when ``ament_index_python`` is missing,
        ``AMENT_PREFIX_PATH`` is unset, or the package is not registered.
    """
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError:
        return None
    try:
        share = get_package_share_directory(PACKAGE_NAME)
    except Exception:  # PackageNotFoundError, or no AMENT_PREFIX_PATH at all
        return None
    return Path(share) / 'config'


def _package_data_config_dir() -> Path:
    """Return the configs installed as package data, ``trum_ros/_config``."""
    return _PACKAGE_ROOT / '_config'


def _source_tree_config_dir() -> Path | None:
    """Return the source tree's ``config/`` folder, if this is a checkout.

    Returns
    -------
    pathlib.Path or None
        ``<repo>/config`` when the directory above the package holds this
        project's ``package.xml`` and ``setup.py``; ``None`` otherwise (so that
        an unrelated ``site-packages/config`` folder is never picked up).
    """
    root = _PACKAGE_ROOT.parent
    if (root / 'setup.py').is_file() and (root / 'package.xml').is_file():
        return root / 'config'
    return None


def candidate_config_dirs() -> List[Path]:
    """List the directories that may hold the configs, in search order.

    Returns
    -------
    list of pathlib.Path
        Ament share ``config`` directory (if registered), installed package
        data, source tree ``config/`` (if running from a checkout). The
        directories are not checked for existence.
    """
    candidates = [
        _ament_config_dir(),
        _package_data_config_dir(),
        _source_tree_config_dir(),
    ]
    return [path for path in candidates if path is not None]


def config_dir() -> Path:
    """Return the directory that holds the YAML configuration files.

    Returns
    -------
    pathlib.Path
        The first existing directory of :func:`candidate_config_dirs`.

    Raises
    ------
    FileNotFoundError
        If none of the candidate directories exists.

    Examples
    --------
    >>> sorted(p.name for p in config_dir().glob('*.yaml'))  # doctest: +SKIP
    ['hdd_pull_spring.yaml', ...]
    """
    candidates = candidate_config_dirs()
    for path in candidates:
        if path.is_dir():
            return path
    raise FileNotFoundError(
        'trum_ros config directory not found; searched: '
        + ', '.join(str(path) for path in candidates))


def config_path(name: str) -> Path:
    """Return the path of one shipped configuration file.

    Parameters
    ----------
    name : str
        File name inside the config directory, e.g.
        ``'hdd_pull_spring.yaml'``.

    Returns
    -------
    pathlib.Path
        The file in the first candidate directory (see
        :func:`candidate_config_dirs`) that contains it.

    Raises
    ------
    ValueError
        If `name` is not a plain relative path inside the config directory.
    FileNotFoundError
        If no candidate directory contains `name`.

    Examples
    --------
    >>> config_path('hdd_pull_spring.yaml').is_file()  # doctest: +SKIP
    True
    """
    relative = Path(name)
    if not name or relative.is_absolute() or '..' in relative.parts:
        raise ValueError(
            f'config name must be a relative path inside the config '
            f'directory, got {name!r}')
    candidates = candidate_config_dirs()
    for directory in candidates:
        path = directory / relative
        if path.is_file():
            return path
    raise FileNotFoundError(
        f'trum_ros config {name!r} not found; searched: '
        + ', '.join(str(path) for path in candidates))
