"""Importing open3d on a machine without the system libusb.

The open3d wheels link ``libusb-1.0.so.0`` (for RealSense cameras we never use). Where the system
does not have it, the ``libusb-package`` wheel (a dependency of film-pip on Linux) ships the same
library; loading it first by its soname lets open3d's own load succeed.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
from pathlib import Path


@functools.cache
def open3d():
    """The ``open3d`` module, or an ImportError that says how to install it."""
    if ctypes.util.find_library("usb-1.0") is None:
        try:
            import libusb_package

            ctypes.CDLL(str(Path(libusb_package.__file__).parent / "libusb-1.0.so"), mode=ctypes.RTLD_GLOBAL)
        except (ImportError, OSError):
            pass  # open3d's own error below names the missing library
    try:
        import open3d as o3d
    except ImportError as err:
        raise ImportError(f"mapping needs open3d ({err}): pip install open3d-cpu libusb-package") from err
    return o3d
