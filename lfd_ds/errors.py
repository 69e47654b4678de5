"""Typed errors of lfd_ds.

Every error raised on purpose by the package derives from :class:`LfdDsError`, so the
command line can turn it into one readable line and a non-zero exit status. Messages say
what was expected and what was found.
"""

from __future__ import annotations

import importlib

__all__ = [
    "LfdDsError",
    "DataError",
    "ConfigError",
    "SolverError",
    "StabilityError",
    "ModelFileError",
    "MissingExtraError",
    "RobotError",
]


class LfdDsError(Exception):
    """Base class of all errors raised on purpose by lfd_ds."""


class DataError(LfdDsError, ValueError):
    """Demonstrations or signals are malformed (NaN, wrong shape, too short, ...)."""


class ConfigError(LfdDsError, ValueError):
    """A task definition, scenario or parameter set is invalid."""


class SolverError(LfdDsError, RuntimeError):
    """A convex program did not reach an optimal solution.

    Parameters
    ----------
    message : str
        What was being solved and what went wrong.
    status : str
        The solver status reported by cvxpy (for example ``"infeasible"``).
    solver : str, optional
        Name of the solver.
    """

    def __init__(self, message: str, status: str, solver: str | None = None):
        self.status = status
        self.solver = solver
        where = f" ({solver})" if solver else ""
        super().__init__(f"{message}: solver status {status!r}{where}")


class StabilityError(LfdDsError):
    """A dynamical system failed its Lyapunov certificate.

    The failing :class:`~lfd_ds.ds.certificate.StabilityReport` is kept in ``report``.
    """

    def __init__(self, message: str, report=None):
        self.report = report
        super().__init__(message)


class ModelFileError(LfdDsError, ValueError):
    """A model file is malformed, truncated, of an unknown version or tampered with."""


class MissingExtraError(LfdDsError, ImportError):
    """An optional dependency is not installed."""


class RobotError(LfdDsError, RuntimeError):
    """A robot could not be reached, refused to start, or stopped on a fault.

    Parameters
    ----------
    message : str
        What happened, what was expected and what was found.
    status : str, optional
        The :class:`~lfd_ds.robots.base.RobotStatus` value of the robot when it is known
        (``"protective-stop"``, ``"disconnected"``, ...).
    """

    def __init__(self, message: str, status: str | None = None):
        self.status = status
        super().__init__(message)


def require(module: str, extra: str):
    """Import an optional dependency or raise :class:`MissingExtraError` naming the extra.

    Parameters
    ----------
    module : str
        Module to import, e.g. ``"pybullet"``.
    extra : str
        The pip extra that provides it, e.g. ``"sim"``.
    """

    try:
        return importlib.import_module(module)
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MissingExtraError(
            f"this feature needs the optional package {module!r}; install it with "
            f"pip install 'lfd-ds[{extra}]'"
        ) from exc
