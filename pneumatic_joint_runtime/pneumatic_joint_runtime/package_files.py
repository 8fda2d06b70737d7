"""Files a package ships: from its installed share directory, or from its source folder.

A package installs its data (parameter schemas, configuration, profiles) under
``share/<package>``; a plain source checkout (offline studies, unit tests) has the same files
in the package's folder, next to its Python package.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

#: The URL scheme of a file a package ships, as in ROS's resource URLs.
PACKAGE_SCHEME = "package://"


def package_directory(package: str) -> Path:
    """``share/<package>`` of the installed ``package``, else its source folder.

    Raises:
        LookupError: ``package`` is neither installed nor importable.
    """
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory(package))
    except (ImportError, LookupError):  # not installed: a plain source checkout
        spec = importlib.util.find_spec(package)
        if spec is None or spec.origin is None:
            raise LookupError(f"package {package!r} is neither installed nor importable") \
                from None
        return Path(spec.origin).resolve().parent.parent


def resolve_path(text: str) -> Path:
    """The file ``text`` names: a path or a ``package://<package>/<path>`` URL.

    A URL names a file the package ships, so that a parameter file can name one without knowing
    where it is installed.

    Raises:
        LookupError: the package of a ``package://`` URL is unknown.
        ValueError: a ``package://`` URL without a path.
    """
    if not text.startswith(PACKAGE_SCHEME):
        return Path(text)
    package, _, relative = text.removeprefix(PACKAGE_SCHEME).partition("/")
    if not package or not relative:
        raise ValueError(f"{text!r}: a package URL is package://<package>/<path>")
    return package_directory(package) / relative
