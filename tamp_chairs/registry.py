"""Plugin registry: roles, decorator registration of built-ins, entry-point discovery.

Each role (``planner``, ``wholebody``, ``posture_scorer``, ``sequencer``) has an abstract base
class; a plugin is a subclass with a class attribute ``name``.  Built-ins register with
:func:`register`; third-party packages declare an entry point in the group that
:data:`ENTRY_POINT_GROUPS` gives for the role (``tamp_chairs.planners``, ``tamp_chairs.wholebody``,
``tamp_chairs.posture_scorers``, ``tamp_chairs.sequencers``); ``--plugin MODULE`` imports a
module (a dotted name or a ``.py`` file) that calls :func:`register` itself.

A plugin that cannot be loaded raises :class:`~tamp_chairs.errors.PluginLoadError`, which names
the plugin (and the line, where known).  An installed entry point that fails to import is skipped
with a one-line warning, so that one broken package does not break the others.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import importlib.util
import logging
import os
import re
import sys
import types
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any, Literal, TypeVar

from tamp_chairs.errors import PluginError, PluginLoadError, PluginNotFound

__all__ = [
    "ENTRY_POINT_GROUPS",
    "ROLES",
    "PluginInfo",
    "create",
    "get",
    "known",
    "list_plugins",
    "load_module",
    "options_for",
    "register",
    "unregister",
]

log = logging.getLogger(__name__)

Role = Literal["planner", "wholebody", "posture_scorer", "sequencer"]
Origin = Literal["built-in", "entry point", "module", "code"]

#: role -> (module of its base class, name of the base class)
ROLES: dict[str, tuple[str, str]] = {
    "planner": ("tamp_chairs.planning.base", "BasePlanner"),
    "wholebody": ("tamp_chairs.wholebody.base", "WholeBodySolver"),
    "posture_scorer": ("tamp_chairs.posture.base", "PostureScorer"),
    "sequencer": ("tamp_chairs.sequencer.base", "Sequencer"),
}

#: role -> the entry-point group in which installed packages declare plugins of that role
ENTRY_POINT_GROUPS: dict[str, str] = {
    "planner": "tamp_chairs.planners",
    "wholebody": "tamp_chairs.wholebody",
    "posture_scorer": "tamp_chairs.posture_scorers",
    "sequencer": "tamp_chairs.sequencers",
}

# Modules whose import registers the built-ins of each role.
_BUILTIN_MODULES: dict[str, tuple[str, ...]] = {
    "planner": ("tamp_chairs.planning",),
    "wholebody": ("tamp_chairs.wholebody",),
    "posture_scorer": ("tamp_chairs.posture",),
    "sequencer": ("tamp_chairs.sequencer",),
}

# Prefix of the sys.modules name of a plugin loaded from a .py file (no real module has it).
_FILE_MODULE_PREFIX = "_tamp_chairs_plugin_"


@dataclass(frozen=True)
class PluginInfo:
    """A registered plugin: its role, name, class and where it came from."""

    role: str
    name: str
    cls: type
    origin: str
    source: str


@dataclass(frozen=True)
class _Loading:
    """A plugin module or entry point being loaded, and what it has registered so far
    (role, name, the entry it replaced) so that a failed load can be undone."""

    origin: str
    source: str
    changes: list[tuple[str, str, PluginInfo | None]] = field(default_factory=list)


_REGISTRY: dict[str, dict[str, PluginInfo]] = {role: {} for role in ROLES}
_discovered: set[str] = set()
_current_origin: list[_Loading] = []

T = TypeVar("T", bound=type)


def _base_class(role: str) -> type:
    if role not in ROLES:
        raise PluginError(f"unknown plugin role {role!r}; roles: {', '.join(ROLES)}")
    module, attr = ROLES[role]
    base = getattr(importlib.import_module(module), attr)
    assert isinstance(base, type)
    return base


def register(role: str, *, override: bool = False) -> Callable[[T], T]:
    """Class decorator that registers a plugin class under ``cls.name`` for ``role``.

    Raises:
        PluginError: the class does not derive from the role's base class, has no ``name``,
            or the name is taken (unless ``override=True``).  While a plugin module or entry
            point is loading, :func:`load_module` and discovery turn it into a
            :class:`~tamp_chairs.errors.PluginLoadError` naming the plugin.
    """

    def decorate(cls: T) -> T:
        base = _base_class(role)
        if not (isinstance(cls, type) and issubclass(cls, base)):
            what = cls.__qualname__ if isinstance(cls, type) else repr(cls)
            raise PluginError(f"{what} is not a subclass of {base.__module__}.{base.__name__}")
        name = getattr(cls, "name", None)
        if not isinstance(name, str) or not name:
            raise PluginError(f"{cls.__qualname__} has no class attribute `name` (a string)")
        loading = _current_origin[-1] if _current_origin else None
        if cls.__module__.startswith("tamp_chairs."):
            origin, source = "built-in", cls.__module__
        elif loading is not None:
            origin, source = loading.origin, loading.source
        else:
            origin, source = "code", cls.__module__
        old = _REGISTRY[role].get(name)
        if old is not None and old.cls is not cls and not override:
            raise PluginError(
                f"{role} {name!r} is already registered by {old.source} ({old.origin}); "
                "pass override=True to replace it"
            )
        _REGISTRY[role][name] = PluginInfo(role, name, cls, origin, source)
        if loading is not None and origin != "built-in":
            loading.changes.append((role, name, old))
        return cls

    return decorate


def unregister(role: str, name: str) -> None:
    """Remove a plugin (for tests that inject plugins)."""
    _REGISTRY[role].pop(name, None)


@contextlib.contextmanager
def _loading(origin: str, source: str) -> Iterator[None]:
    """Register what runs inside under ``origin``/``source``; undo those registrations if it
    raises."""
    load = _Loading(origin, source)
    _current_origin.append(load)
    try:
        yield
    except BaseException:
        for role, name, old in reversed(load.changes):
            if old is None:
                _REGISTRY[role].pop(name, None)
            else:
                _REGISTRY[role][name] = old
        raise
    finally:
        _current_origin.pop()


def _flat(text: str) -> str:
    """``text`` on one line."""
    return " ".join(text.split())


def _describe(exc: BaseException) -> str:
    """``Type: message`` of ``exc``, on one line."""
    text = _flat(str(exc))
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _line_in(exc: BaseException, module_name: str) -> tuple[str, int] | None:
    """File and line of the deepest frame of module ``module_name`` in ``exc``'s traceback."""
    found = None
    tb = exc.__traceback__
    while tb is not None:
        if tb.tb_frame.f_globals.get("__name__") == module_name:
            found = (tb.tb_frame.f_code.co_filename, tb.tb_lineno)
        tb = tb.tb_next
    return found


def _load_error(exc: BaseException, module_name: str) -> tuple[str, str | None, int | None]:
    """What went wrong while importing plugin module ``module_name``: the message, and the file
    and line where it went wrong (where known)."""
    where = _line_in(exc, module_name)
    if isinstance(exc, SyntaxError) and where is None:  # the module itself does not compile
        return f"syntax error: {_flat(exc.msg)}", exc.filename, exc.lineno
    if isinstance(exc, PluginError):
        message = _flat(str(exc))
    else:
        message = f"import failed: {_describe(exc)}"
    if where is None:
        return message, None, None
    return message, where[0], where[1]


def _load_entry_point(role: str, group: str, ep: metadata.EntryPoint) -> None:
    dist = ep.dist.name if ep.dist is not None else "?"
    shown = f"entry point {ep.name} = {ep.value} ({dist}, group {group})"
    try:
        with _loading("entry point", f"{dist}:{ep.value}"):
            obj = ep.load()
            if isinstance(obj, types.ModuleType):
                return  # the module registers its plugins itself
            if not isinstance(obj, type):
                raise PluginError(f"{ep.value} is a {type(obj).__name__}, not a class or module")
            if not any(p.cls is obj for p in _REGISTRY[role].values()):
                register(role)(obj)
    except PluginError as exc:
        raise PluginLoadError(_flat(str(exc)), file=shown) from exc
    except (Exception, SystemExit) as exc:  # one broken package must not break the others
        log.warning("skipped %s: %s", shown, _describe(exc))


def _discover(role: str) -> None:
    if role in _discovered:
        return
    _discovered.add(role)
    for module in _BUILTIN_MODULES[role]:
        importlib.import_module(module)
    group = ENTRY_POINT_GROUPS[role]
    try:
        for ep in metadata.entry_points(group=group):
            _load_entry_point(role, group, ep)
    except PluginLoadError:
        _discovered.discard(role)  # every look-up reports it, not only the first
        raise


def _is_path(module: str) -> bool:
    """Whether ``module`` names a file (``x.py``, ``dir/x``, an existing file) or a module."""
    seps = [s for s in (os.sep, os.altsep, "/") if s]
    if module.endswith(".py") or any(s in module for s in seps) or Path(module).is_file():
        return True
    return not all(part.isidentifier() for part in module.split("."))


def _file_module_name(path: Path) -> str:
    """The ``sys.modules`` name of the plugin file at ``path`` (absolute): unique per path and
    unlike any real module's."""
    stem = re.sub(r"\W", "_", path.stem)
    digest = hashlib.sha256(str(path).encode()).hexdigest()[:12]
    return f"{_FILE_MODULE_PREFIX}{stem}_{digest}"


def _load_file(module: str) -> None:
    path = Path(module)
    if not module:
        raise PluginLoadError("empty plugin name; give a module name or a .py file")
    if path.is_dir():
        raise PluginLoadError("is a directory, not a .py plugin file", file=module)
    if not path.exists():
        raise PluginLoadError("no such plugin file", file=module)
    if path.suffix != ".py":
        raise PluginLoadError("not a .py file", file=module)
    if not path.is_file():
        raise PluginLoadError("not a regular file", file=module)
    resolved = path.resolve()
    name = _file_module_name(resolved)
    if name in sys.modules:
        return  # loaded before
    spec = importlib.util.spec_from_file_location(name, resolved)
    if spec is None or spec.loader is None:
        raise PluginLoadError("cannot be imported as a Python module", file=module)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod  # dataclasses and typing look the module up while it executes
    try:
        with _loading("module", module):
            spec.loader.exec_module(mod)
    except (Exception, SystemExit) as exc:
        if sys.modules.get(name) is mod:
            del sys.modules[name]
        if isinstance(exc, PluginLoadError):
            raise
        message, _, line = _load_error(exc, name)
        raise PluginLoadError(message, file=module, line=line) from exc


def _load_dotted(module: str) -> None:
    try:
        with _loading("module", module):
            importlib.import_module(module)
    except PluginLoadError:
        raise
    except ModuleNotFoundError as exc:
        if exc.name is not None and (module == exc.name or module.startswith(exc.name + ".")):
            message = f"no module named {exc.name!r}; a plugin is a module name or a .py file"
            if Path(module).is_dir():
                message = "is a directory, not a .py plugin file or a module"
            raise PluginLoadError(message, file=module) from exc
        message, file, line = _load_error(exc, module)
        raise PluginLoadError(f"{message} (plugin {module})", file=file, line=line) from exc
    except (Exception, SystemExit) as exc:
        message, file, line = _load_error(exc, module)
        if file is None:
            raise PluginLoadError(message, file=module) from exc
        raise PluginLoadError(f"{message} (plugin {module})", file=file, line=line) from exc


def load_module(module: str) -> None:
    """Import ``module`` (a dotted module name or a path to a ``.py`` file); it registers its
    plugins itself.  Loading the same module or file again does nothing.

    A file is imported as a module named after its path (``_tamp_chairs_plugin_<stem>_<hash>``)
    so that it cannot shadow a real module.

    Raises:
        PluginLoadError: the file or module is missing (or is a directory), fails to import (a
            syntax error gives its line), or registers an invalid plugin (not a subclass of
            the role's base class, a name already taken); nothing it registered is kept.
    """
    for role in ROLES:
        _discover(role)
    if _is_path(module):
        _load_file(module)
    else:
        _load_dotted(module)


def get(role: str, name: str) -> type[Any]:
    """The plugin class registered as ``name`` for ``role``.

    Raises:
        PluginNotFound: no such name; the message lists the known names.
    """
    _base_class(role)
    _discover(role)
    try:
        return _REGISTRY[role][name].cls
    except KeyError:
        raise PluginNotFound(role, name, list(_REGISTRY[role])) from None


def options_for(role: str, name: str, options: Any = None) -> Any:
    """The ``Options`` instance of plugin ``name`` of ``role`` from ``options`` (``None``, a
    mapping checked key by key and value by value, or an ``Options`` instance); ``None`` for
    a plugin that takes no options.

    Raises:
        PluginNotFound: no such plugin.
        ConfigError: an unknown option or a value of the wrong type, or options for a plugin
            that takes none.
    """
    from tamp_chairs.errors import ConfigError
    from tamp_chairs.options import options_from_mapping

    cls = get(role, name)
    where = f"{role}_options"
    if cls.Options is not None:
        return options_from_mapping(cls.Options, options, where)
    if options:
        raise ConfigError(f"{role} {name!r} takes no options", key=where)
    return None


def create(role: str, name: str, options: Any = None, **deps: Any) -> Any:
    """A new instance of plugin ``name`` of ``role``: ``cls(options, **deps)``, its options
    checked by :func:`options_for` (``deps``: what the role's plugins are built with, e.g.
    ``robot=`` for a whole-body solver).

    Raises:
        PluginNotFound: no such plugin.
        ConfigError: bad options.
    """
    return get(role, name)(options_for(role, name, options), **deps)


def known(role: str) -> list[str]:
    """Names registered for ``role``, sorted."""
    _base_class(role)
    _discover(role)
    return sorted(_REGISTRY[role])


def list_plugins() -> Iterator[PluginInfo]:
    """Every registered plugin of every role."""
    for role in ROLES:
        _discover(role)
        yield from sorted(_REGISTRY[role].values(), key=lambda p: p.name)
