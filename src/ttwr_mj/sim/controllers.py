"""Controllers from outside the package: a user's class named ``FILE.py:ClassName`` or
``module:ClassName``, loaded, checked and built with its keyword arguments
(``docs/controllers.md``).

A :class:`ControllerClass` names the class (``source``) and the keyword arguments its
constructor takes (``kwargs``, from the ``[controller]`` table of a scenario file). It is
checked when it is made: the file or module must load, the class must exist, and an instance
built with the keyword arguments must have ``reset`` and ``__call__``; anything else raises
:class:`~ttwr_mj.core.errors.ConfigError` naming the controller, before any run starts. A
controller that fails while it runs is the runner's business (:mod:`ttwr_mj.sim.loop`: the run
is flagged ``error``).

``source`` may also be one of :data:`NAMED`: ``paper`` (the paper's controller, which a
scenario holds as ``controller_class = None``) and ``baseline`` (the position-feedback
baseline :class:`ttwr_mj.core.tracking.PoseTracker`).

A file is loaded once per process, as a module named by its resolved path, so that the
controller's class reads ``/path/to/FILE.py:ClassName`` in every message
(:func:`ttwr_mj.core.contract.controller_name`).
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ttwr_mj.core.errors import ConfigError

#: Controllers known by a name: ``paper`` (None: the paper's controller, built from the
#: scenario's gains) and ``baseline``.
NAMED = {"paper": None, "baseline": "ttwr_mj.core.tracking:PoseTracker"}
FORMAT = "FILE.py:ClassName or module:ClassName (or one of: " + ", ".join(NAMED) + ")"


def resolve(source: str, folder: Path | None = None) -> str | None:
    """``source`` as :class:`ControllerClass` keeps it: a name of :data:`NAMED` replaced by
    its class (None for ``paper``), a file made absolute (relative to ``folder``, default the
    working directory).

    Raises
    ------
    ConfigError
        ``source`` is not of the form ``FILE.py:ClassName`` or ``module:ClassName``.
    """
    if source in NAMED:
        return NAMED[source]
    where, sep, name = source.rpartition(":")
    if not sep or not where or not name.isidentifier():
        raise ConfigError(f"controller {source!r} is not {FORMAT}")
    if where.endswith(".py"):
        where = str(((folder or Path.cwd()) / where).resolve())
    return f"{where}:{name}"


def load_class(source: str) -> Any:
    """The class (or factory) that ``source`` (``FILE.py:ClassName`` or ``module:ClassName``,
    as :func:`resolve` returns it) names.

    Raises
    ------
    ConfigError
        The file is missing or does not load (any exception while it runs), the module does
        not import, or it has no such attribute.
    """
    where, _, name = source.rpartition(":")
    label = f"controller {source!r}"
    try:
        if where.endswith(".py"):
            module = sys.modules.get(where) or _load_file(Path(where))
        else:
            module = importlib.import_module(where)
    except ConfigError:
        raise
    except Exception as exc:  # anything the user's code raises while it loads
        kind = "file" if where.endswith(".py") else "module"
        raise ConfigError(f"{label}: the {kind} {where!r} does not load: "
                          f"{type(exc).__name__}: {exc}") from None
    if not hasattr(module, name):
        found = sorted(k for k, v in vars(module).items()
                       if isinstance(v, type) and v.__module__ == module.__name__)
        raise ConfigError(f"{label}: {where!r} has no {name!r} (its classes: "
                          f"{', '.join(found) or 'none'})")
    return getattr(module, name)


def _load_file(file: Path) -> Any:
    if not file.is_file():
        raise ConfigError(f"controller file {str(file)!r}: no such file")
    name = str(file)
    spec = importlib.util.spec_from_file_location(name, file)
    if spec is None or spec.loader is None:
        raise ConfigError(f"controller file {name!r}: not a Python file")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses and typing look their module up here
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


@dataclass(frozen=True)
class ControllerClass:
    """A user's controller class and its keyword arguments, checked on construction.

    Parameters
    ----------
    source:
        ``FILE.py:ClassName`` (an absolute path; :func:`resolve` makes one) or
        ``module:ClassName``.
    kwargs:
        Keyword arguments of its constructor (JSON-serialisable: a scenario file's values).

    Raises
    ------
    ConfigError
        The class does not load (:func:`load_class`), its constructor refuses the keyword
        arguments (or raises), or what it builds lacks ``reset`` or ``__call__``.
    """

    source: str
    kwargs: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "kwargs", dict(self.kwargs))
        self.build()

    def build(self) -> Any:
        """A new instance: the class called with the keyword arguments."""
        factory = load_class(self.source)
        label = f"controller {self.source!r}"
        if not callable(factory):
            raise ConfigError(f"{label}: {factory!r} is not a class")
        try:
            controller = factory(**self.kwargs)
        except Exception as exc:  # the user's constructor: refused arguments, own checks
            args = ", ".join(f"{k}={v!r}" for k, v in self.kwargs.items())
            raise ConfigError(f"{label}: building it with ({args}) raised "
                              f"{type(exc).__name__}: {exc}") from None
        missing = [m for m in ("reset", "__call__") if not callable(getattr(controller, m, None))]
        if missing:
            raise ConfigError(f"{label}: its instances lack {' and '.join(missing)} (a "
                              "controller has reset(scenario) and __call__(obs) -> (T_r, T_l))")
        return controller

    @property
    def vectorised(self) -> bool:
        """Whether the class declares ``vectorised = True`` (one instance drives a batch)."""
        return bool(getattr(load_class(self.source), "vectorised", False))

    def describe(self) -> dict[str, Any]:
        """JSON-serialisable record: ``{"class": source, "kwargs": {...}}``."""
        return {"class": self.source, "kwargs": dict(self.kwargs)}


def from_spec(spec: str, folder: Path | None = None) -> ControllerClass | None:
    """The controller that ``spec`` names (``--controller``: :func:`resolve`, no keyword
    arguments), or None for the paper's.

    Raises
    ------
    ConfigError
        As :func:`resolve` and :class:`ControllerClass`.
    """
    source = resolve(spec, folder)
    return None if source is None else ControllerClass(source)
