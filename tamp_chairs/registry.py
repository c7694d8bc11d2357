"""Plugin registry: roles, decorator registration of built-ins, entry-point discovery.

Each role (``planner``, ``wholebody``, ``posture_scorer``, ``sequencer``) has an abstract base
class; a plugin is a subclass with a class attribute ``name``.  Built-ins register with
:func:`register`; third-party packages declare an entry point in group ``tamp_chairs.<role>s``;
``--plugin MODULE`` imports a module that calls :func:`register` itself.
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from importlib import metadata
from typing import Any, Literal, TypeVar

from tamp_chairs.errors import PluginError, PluginNotFound

__all__ = [
    "ROLES",
    "PluginInfo",
    "get",
    "known",
    "list_plugins",
    "load_module",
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

# Modules whose import registers the built-ins of each role.
_BUILTIN_MODULES: dict[str, tuple[str, ...]] = {
    "planner": ("tamp_chairs.planning",),
    "wholebody": ("tamp_chairs.wholebody",),
    "posture_scorer": ("tamp_chairs.posture",),
    "sequencer": ("tamp_chairs.sequencer",),
}


@dataclass(frozen=True)
class PluginInfo:
    """A registered plugin: its role, name, class and where it came from."""

    role: str
    name: str
    cls: type
    origin: str
    source: str


_REGISTRY: dict[str, dict[str, PluginInfo]] = {role: {} for role in ROLES}
_discovered: set[str] = set()
_current_origin: list[tuple[str, str]] = []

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
            or the name is taken (unless ``override=True``).
    """

    def decorate(cls: T) -> T:
        base = _base_class(role)
        if not (isinstance(cls, type) and issubclass(cls, base)):
            raise PluginError(f"{cls!r} is not a subclass of {base.__module__}.{base.__name__}")
        name = getattr(cls, "name", None)
        if not isinstance(name, str) or not name:
            raise PluginError(f"{cls.__qualname__} has no class attribute `name` (a string)")
        origin, source = _current_origin[-1] if _current_origin else ("code", cls.__module__)
        if cls.__module__.startswith("tamp_chairs.") and origin == "code":
            origin = "built-in"
        old = _REGISTRY[role].get(name)
        if old is not None and old.cls is not cls and not override:
            raise PluginError(
                f"{role} {name!r} is already registered by {old.source} ({old.origin}); "
                "pass override=True to replace it"
            )
        _REGISTRY[role][name] = PluginInfo(role, name, cls, origin, source)
        return cls

    return decorate


def unregister(role: str, name: str) -> None:
    """Remove a plugin (for tests that inject plugins)."""
    _REGISTRY[role].pop(name, None)


def _discover(role: str) -> None:
    if role in _discovered:
        return
    _discovered.add(role)
    for module in _BUILTIN_MODULES[role]:
        importlib.import_module(module)
    group = f"tamp_chairs.{role}s"
    for ep in metadata.entry_points(group=group):
        _current_origin.append(("entry point", f"{ep.dist.name if ep.dist else '?'}:{ep.value}"))
        try:
            obj = ep.load()
            if isinstance(obj, type) and ep.name not in _REGISTRY[role]:
                register(role)(obj)
        except PluginError:
            raise
        except Exception as exc:  # a broken third-party plugin must not break the others
            log.warning("entry point %s in %s failed to load: %s", ep.name, group, exc)
        finally:
            _current_origin.pop()


def load_module(module: str) -> None:
    """Import ``module`` (a dotted name or a path to a ``.py`` file); it registers itself."""
    for role in ROLES:
        _discover(role)
    _current_origin.append(("module", module))
    try:
        if module.endswith(".py"):
            import importlib.util
            from pathlib import Path

            path = Path(module)
            if not path.is_file():
                raise PluginNotFound("plugin module", module, [])
            spec = importlib.util.spec_from_file_location(path.stem, path)
            assert spec is not None and spec.loader is not None
            mod = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(mod)
        else:
            try:
                importlib.import_module(module)
            except ModuleNotFoundError as exc:
                raise PluginNotFound("plugin module", module, []) from exc
    finally:
        _current_origin.pop()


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
