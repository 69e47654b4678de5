"""ur_rtde's method signatures, read from the wheel's pybind11 docstrings, for checking fakes of it.

The compiled classes of ur_rtde (``rtde_control.RTDEControlInterface``,
``rtde_receive.RTDEReceiveInterface``) have no signature :func:`inspect.signature` can read, so
``unittest.mock.create_autospec`` checks no arguments of their methods. Their docstrings start
with the signature, one line per overload::

    speedL(self: rtde_control.RTDEControlInterface, xd: list[float], acceleration: float = 0.25, ...) -> bool

:func:`pybind_signatures` parses those lines; :func:`strict_autospec` is an autospec whose
methods check every call against them (names, arity, and the kinds ``float``, ``int``, ``bool``,
``list[float]``); :func:`signature_mismatches` compares an object standing in for a class (the
emulator's interfaces) with the real class, so the stand-in cannot drift from the wheel.
"""

from __future__ import annotations

import ast
import inspect
import numbers
import re
from collections.abc import Callable, Sequence
from unittest import mock

import numpy as np

__all__ = ["pybind_signatures", "strict_autospec", "signature_mismatches", "NO_DEFAULT"]

_LINE = re.compile(r"^(?:\d+\.\s+)?(\w+)\((.*)\)\s*->\s*(.+)$")
#: The default of a parameter that has none.
NO_DEFAULT = inspect.Parameter.empty


def _split(text: str, sep: str = ",") -> list[str]:
    """Split at top-level ``sep`` (outside brackets and ``<...>`` reprs)."""
    out, depth, cur = [], 0, []
    for ch in text:
        if ch in "[(<{":
            depth += 1
        elif ch in "])>}":
            depth -= 1
        if ch == sep and depth == 0:
            out.append("".join(cur).strip())
            cur = []
        else:
            cur.append(ch)
    tail = "".join(cur).strip()
    if tail:
        out.append(tail)
    return out


def _default(text: str):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text                       # an enum repr such as <Flags.FLAG_UPLOAD_SCRIPT: 1>


def _parameter(text: str) -> inspect.Parameter:
    head, _, default = text.partition(" = ")
    name, _, annotation = head.partition(":")
    return inspect.Parameter(name.strip(), inspect.Parameter.POSITIONAL_OR_KEYWORD,
                             default=_default(default.strip()) if default else NO_DEFAULT,
                             annotation=annotation.strip() or NO_DEFAULT)


def pybind_signatures(function) -> list[inspect.Signature]:
    """The signatures in a pybind11 docstring, one per overload, without ``self``.

    Parameters
    ----------
    function : callable
        A method of a compiled class (or anything with such a ``__doc__``).

    Returns
    -------
    list of inspect.Signature
        Empty when the docstring has no signature line.
    """
    name = getattr(function, "__name__", "")
    out = []
    for line in (function.__doc__ or "").splitlines():
        m = _LINE.match(line.strip())
        if m is None or m.group(1) != name:
            continue
        params = [_parameter(p) for p in _split(m.group(2))]
        params = [p for p in params if p.name != "self"]
        out.append(inspect.Signature(params, return_annotation=m.group(3).strip()))
    return out


def _kind_ok(annotation, value) -> bool:
    if annotation == "float":
        return isinstance(value, numbers.Real) and not isinstance(value, bool)
    if annotation == "int":
        return isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if annotation == "bool":
        return isinstance(value, (bool, np.bool_))
    if annotation == "list[float]":
        return (isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes))
                and all(isinstance(a, numbers.Real) and not isinstance(a, bool) for a in value))
    return True


def _checker(owner: str, name: str, signatures: list[inspect.Signature], behaviour: Callable | None):
    def check(*args, **kwargs):
        problems = []
        for sig in signatures:
            try:
                bound = sig.bind(*args, **kwargs)
            except TypeError as exc:
                problems.append(str(exc))
                continue
            wrong = [p for p, v in bound.arguments.items() if not _kind_ok(sig.parameters[p].annotation, v)]
            if wrong:
                problems.append(f"wrong kind of {wrong}")
                continue
            return mock.DEFAULT if behaviour is None else behaviour(*args, **kwargs)
        raise TypeError(f"{owner}.{name}{tuple(args)} {kwargs or ''}: matches none of "
                        f"{[str(s) for s in signatures]} ({'; '.join(problems)})")

    return check


def strict_autospec(cls, **behaviours: Callable):
    """``create_autospec(cls, instance=True, spec_set=True)`` whose methods check their calls.

    Parameters
    ----------
    cls : type
        A compiled class of ur_rtde.
    **behaviours
        ``name=callable``: what a method does once its call is checked (its return value is the
        method's); the others return their ``return_value`` (set it in the test).

    Returns
    -------
    unittest.mock.NonCallableMagicMock
        Calls that match no docstring signature raise ``TypeError``; unknown attributes raise
        ``AttributeError``.
    """
    fake = mock.create_autospec(cls, instance=True, spec_set=True)
    for name in dir(cls):
        if name.startswith("_"):
            continue
        attr = getattr(cls, name)
        sigs = pybind_signatures(attr) if callable(attr) else []
        if sigs:
            getattr(fake, name).side_effect = _checker(cls.__name__, name, sigs, behaviours.pop(name, None))
    if behaviours:
        raise AttributeError(f"{cls.__name__} has no documented methods {sorted(behaviours)}")
    return fake


def signature_mismatches(stand_in, cls, names: Sequence[str] | None = None) -> list[str]:
    """How the public methods of ``stand_in`` differ from ``cls``'s (names, order, defaults).

    Parameters
    ----------
    stand_in : object
        An object offering some of ``cls``'s methods (the emulator's interfaces).
    cls : type
        The real class.
    names : sequence of str, optional
        The methods to compare; default every public method of ``stand_in``.

    Returns
    -------
    list of str
        One line per problem: a method ``cls`` lacks, one without a docstring signature, or a
        signature that matches none of the overloads. Empty when they agree.
    """
    if names is None:
        names = [n for n in dir(stand_in) if not n.startswith("_") and callable(getattr(stand_in, n))]
    out = []
    for name in names:
        if not hasattr(stand_in, name):
            out.append(f"{name}: missing from {type(stand_in).__name__}")
            continue
        if not hasattr(cls, name):
            out.append(f"{name}: {cls.__name__} has no such method")
            continue
        real = pybind_signatures(getattr(cls, name))
        if not real:
            out.append(f"{name}: no signature in {cls.__name__}.{name}.__doc__")
            continue
        mine = inspect.signature(getattr(stand_in, name))
        got = [(p.name, p.default) for p in mine.parameters.values()]
        if not any(got == [(p.name, p.default) for p in s.parameters.values()] for s in real):
            out.append(f"{name}{mine}: expected {' or '.join(str(s) for s in real)}")
    return out
