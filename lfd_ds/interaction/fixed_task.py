"""One dynamical system as the task of a session, without task adaptation.

The robot experiments of Sec. 6.1 and 6.2 of Khoramshahi & Billard (2020) run one motion
generator throughout: the null DS ``x_t' = 0`` (Fig. 11: the robot holds its position and only
reacts to guidance) or one trained DS (Fig. 12: reach right). :class:`FixedTask` wraps that DS so
that a session records it like an adaptive task: its :attr:`task_names` and constant
:attr:`beliefs` (all on the one task) line up with those of
:class:`~lfd_ds.interaction.adaptation.TaskAdaptation`, while the controller sees a plain DS
(``task(x)`` and the ``at_point`` fast path) that nothing adapts.

References
----------
M. Khoramshahi and A. Billard, "A dynamical system approach for detection and reaction to human
guidance in physical human-robot interaction", Autonomous Robots 44, 1411-1429, 2020 (eqs. 1-2).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from lfd_ds.ds.analytic import NullDS
from lfd_ds.errors import ConfigError
from lfd_ds.interaction.adaptation import NULL_NAME

__all__ = ["FixedTask"]


class FixedTask:
    """A DS that is the whole task: ``x_t' = f(x)`` (eq. 2), or the null DS.

    Parameters
    ----------
    ds : DS or None
        The motion generator (``ds(X)``, ``dim``; ``at_point`` is used when it has one). None: the
        null DS of dimension ``dim``.
    name : str or None
        The task's name; None for the null DS.
    dim : int, default 3
        State dimension of the null DS (ignored with a DS).

    Attributes
    ----------
    task_names : tuple of str
        ``("null",)`` for the null DS, else ``("null", name)``, as a
        :class:`~lfd_ds.interaction.adaptation.TaskAdaptation` names its beliefs.
    beliefs : ndarray, shape (len(task_names),)
        All on the last name, constant.

    Examples
    --------
    >>> hold = FixedTask(None, None)
    >>> hold.task_names, hold.beliefs.tolist(), hold.at_point([0.1, 0.2, 0.3])
    (('null',), [1.0], [0.0, 0.0, 0.0])
    """

    def __init__(self, ds, name: str | None, *, dim: int = 3):
        if (ds is None) != (name is None):
            raise ConfigError(f"FixedTask: expected a DS with a name, or neither (the null DS), found "
                              f"ds={type(ds).__name__}, name={name!r}")
        if name == NULL_NAME:
            raise ConfigError(f"FixedTask: expected a task name other than {NULL_NAME!r} (the null DS's), "
                              f"found {name!r}")
        self._ds = NullDS(dim) if ds is None else ds
        self._name = name
        self._names = (NULL_NAME,) if name is None else (NULL_NAME, name)
        b = np.zeros(len(self._names))
        b[-1] = 1.0
        self._beliefs = b
        fast = getattr(self._ds, "at_point", None)
        self._fast = fast if fast is not None else (lambda x: np.asarray(self._ds(np.array(x))).tolist())

    @property
    def dim(self) -> int:
        """State dimension d."""
        return int(self._ds.dim)

    @property
    def name(self) -> str | None:
        """The task's name (None: the null DS)."""
        return self._name

    @property
    def ds(self):
        """The wrapped DS."""
        return self._ds

    @property
    def task_names(self) -> tuple[str, ...]:
        return self._names

    @property
    def beliefs(self) -> np.ndarray:
        return self._beliefs.copy()

    @property
    def active_task(self) -> str:
        """The task the robot runs (``"null"`` for the null DS)."""
        return self._names[-1]

    def __call__(self, X: npt.ArrayLike) -> np.ndarray:
        """``f(X)``, vectorised like every DS (m/s)."""
        return self._ds(X)

    def at_point(self, x: Sequence[float]) -> list[float]:
        """``f(x)`` on a list of d floats (the controller's fast path)."""
        return self._fast(x)

    def __repr__(self) -> str:
        return f"FixedTask({self._names[-1]!r})"
