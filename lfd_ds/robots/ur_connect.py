"""Connecting to a UR controller with ur_rtde: importing the wheel (or saying why it is missing) and
making the two RTDE interfaces, with every failure as one clear line."""

from __future__ import annotations

import contextlib
import os
import platform
import sys
import tempfile
from collections.abc import Iterator

from lfd_ds.errors import MissingExtraError, RobotError
from lfd_ds.robots.base import RobotStatus

__all__ = ["connect", "load_rtde", "rtde_wheel_exists"]


def rtde_wheel_exists(implementation: str, version: tuple[int, int], system: str, machine: str) -> bool:
    """Whether ur-rtde 1.6 ships a wheel for this interpreter: CPython 3.10-3.12 on linux x86_64 or
    64-bit Windows (the 1.6.5 files on PyPI)."""
    if implementation != "CPython" or not (3, 10) <= tuple(version)[:2] <= (3, 12):
        return False
    return ((system.startswith("linux") and machine == "x86_64")
            or (system in ("win32", "windows") and machine.upper() in ("AMD64", "X86_64")))


def load_rtde():
    """Import ur_rtde's ``rtde_control`` and ``rtde_receive``, or say why they are unavailable.

    Raises
    ------
    MissingExtraError
        With the reason: the extra is not installed, or this Python has no ur_rtde wheel.
    """
    try:
        import rtde_control
        import rtde_receive
    except ImportError as exc:
        impl, version = platform.python_implementation(), sys.version_info[:2]
        here = f"{impl} {version[0]}.{version[1]} on {sys.platform} {platform.machine()}"
        how = ("install it with pip install 'lfd-ds[ur]'"
               if rtde_wheel_exists(impl, version, sys.platform, platform.machine()) else
               "ur-rtde 1.6 has wheels for CPython 3.10-3.12 on linux x86_64 and Windows; use one of those "
               "Pythons (or build ur_rtde from source)")
        raise MissingExtraError(f"a UR robot needs the package ur-rtde (modules rtde_control and "
                                f"rtde_receive), which is not importable on {here}; {how}") from exc
    return rtde_control, rtde_receive


@contextlib.contextmanager
def _native_stderr(out: list[str]) -> Iterator[None]:
    """Collect what native code writes to file descriptor 2 (ur_rtde prints its connection errors
    there) into ``out``, so an error becomes one line."""
    try:
        saved = os.dup(2)
    except OSError:  # pragma: no cover - no file descriptor 2
        yield
        return
    with tempfile.TemporaryFile() as tmp:
        sys.stderr.flush()
        os.dup2(tmp.fileno(), 2)
        try:
            yield
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode(errors="replace"))


def connect(host: str, frequency: float | None = None):
    """Connect to the UR controller at ``host``: ``(RTDEControlInterface, RTDEReceiveInterface)``.

    The receive interface is made first (it uploads nothing); ``frequency`` None is the robot's
    own rate. What ur_rtde prints on failure goes into the error's one line.

    Raises
    ------
    MissingExtraError
        If ur_rtde is not importable (and why).
    RobotError
        If nothing answers there.
    """
    rtde_control, rtde_receive = load_rtde()
    rate = -1.0 if frequency is None else float(frequency)
    printed: list[str] = []
    receive = control = None
    try:
        with _native_stderr(printed):
            receive = rtde_receive.RTDEReceiveInterface(host, rate)
            control = rtde_control.RTDEControlInterface(host, rate)
    except RuntimeError as exc:
        if receive is not None:
            with contextlib.suppress(Exception):
                receive.disconnect()
        said = " ".join(" ".join(printed).split())
        said = f"; ur_rtde said: {said}" if said else ""
        raise RobotError(f"ur:{host}: could not connect to a UR controller there "
                         f"({' '.join(str(exc).split())}{said}); expected a robot or URSim with RTDE on "
                         f"port 30004 and the dashboard on 29999 (check the IP, the cable, that the arm is "
                         f"powered on and, on PolyScope 5.5+, in Remote Control)",
                         RobotStatus.DISCONNECTED.value) from exc
    if printed and printed[0]:
        sys.stderr.write(printed[0])
    return control, receive
