"""Griffe extension for the API reference: Sphinx roles in docstrings become links.

pinik's docstrings name other objects the Sphinx way (:func:`pinik.solve`,
:class:`~pinik.Target`, :meth:`upright`). mkdocstrings reads Markdown, so this
extension rewrites each role, once the package is loaded, into

* a cross-reference ``[`pinik.solve`][pinik.ik.solve.solve]`` when the object it
  names is one the reference pages render (every name of ``pinik.__all__`` and
  the public objects of the modules in ``MODULES``, with their documented
  members), or
* plain code ``pinik.search.minimize.minimize`` otherwise (private helpers, other
  libraries), so that no link can dangle in strict mode.

A leading ``~`` keeps only the last part of the name, as in Sphinx. A module
shadowed by the function it exports (``pinik.solve`` is the function at run
time, and also the name of its module) stands for that function.

It also checks that ``::: pinik`` can show every name of ``pinik.__all__``: a
name whose module has the same name, or a constant without a docstring, is not
shown there and needs its own entry on ``docs/reference/pinik.md`` (and in
``LISTED_SEPARATELY``); the strict build fails with a warning until it has one.
"""

from __future__ import annotations

import re

import griffe

MODULES = (
    "pinik.viz",
    "pinik.apps.transport",
    "pinik.apps.rig",
    "pinik.search.minimize",
    "pinik.ik.targetset",
    "pinik.apps.treegrasp",
)
"""Modules with a reference page of their own (besides ``pinik`` itself)."""

LISTED_SEPARATELY = ("solve", "grasp", "PRESETS", "__version__")
"""Exports with an entry of their own on the ``pinik`` reference page."""

ROLE = re.compile(
    r":(?:py:)?(?:func|class|meth|mod|attr|data|exc|obj|const):`(~?)([\w.]+)(?:\(\))?`"
)


def _final(obj):
    """The object behind an alias (None if it cannot be resolved, e.g. another library)."""
    try:
        while isinstance(obj, griffe.Alias):
            obj = obj.final_target
    except (griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None
    return obj


def _unshadow(obj):
    """A module that exports a function or class of its own name stands for that object."""
    if isinstance(obj, griffe.Module) and obj.name in obj.members:
        inner = _final(obj.members[obj.name])
        if inner is not None and not isinstance(inner, griffe.Module):
            return inner
    return obj


def _documented(obj, into: set[str]) -> None:
    """Add ``obj`` and its public, documented members (recursively) to ``into``."""
    into.add(obj.path)
    if not isinstance(obj, (griffe.Class, griffe.Module)):
        return
    for name, member in obj.members.items():
        if name.startswith("_") or isinstance(member, griffe.Alias):
            continue
        if isinstance(member, griffe.Module):
            continue  # submodules have pages of their own, or none
        if member.docstring is None:
            continue
        _documented(member, into)


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx roles in every docstring of the package into Markdown."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs) -> None:
        """Collect what the reference renders, then rewrite the docstrings."""
        if pkg.name != "pinik":
            return
        rendered: set[str] = set()
        for name in map(str, pkg.exports or ()):
            target = _final(pkg.members.get(name))
            if target is None:
                continue
            hidden = isinstance(target, griffe.Module) or target.docstring is None
            if hidden and name not in LISTED_SEPARATELY:
                griffe.logger.warning(
                    f"pinik.{name} is in __all__ but '::: pinik' does not show it (a module of "
                    "the same name, or no docstring): give it an entry of its own in "
                    "docs/reference/pinik.md and add it to LISTED_SEPARATELY in " + __file__
                )
            _documented(_unshadow(target), rendered)
        for path in MODULES:
            module = _final(loader.modules_collection.get_member(path))
            if module is not None:
                _documented(module, rendered)
        self.rendered = rendered
        self.collection = loader.modules_collection
        self._rewrite(pkg)

    # ------------------------------------------------------------------ helpers
    def _rewrite(self, obj) -> None:
        if isinstance(obj, griffe.Alias):
            return
        if obj.docstring is not None:
            obj.docstring.value = ROLE.sub(lambda m: self._replace(obj, m), obj.docstring.value)
        for member in obj.members.values():
            if not isinstance(member, griffe.Alias):
                self._rewrite(member)

    def _lookup(self, scope, name: str):
        """``name`` seen from the docstring of ``scope``: its members, its parents', absolute."""
        first, _, rest = name.partition(".")
        while scope is not None:
            if first in scope.members:
                try:
                    obj = _final(scope.members[first])
                    for part in rest.split(".") if rest else ():
                        obj = _final(obj.members[part])
                    return obj
                except (KeyError, AttributeError):
                    return None
            scope = scope.parent
        try:
            return _final(self.collection.get_member(name))
        except (KeyError, AttributeError, ValueError):
            return None

    def _replace(self, obj, match: re.Match) -> str:
        short, name = match.group(1), match.group(2)
        text = name.rsplit(".", 1)[-1] if short else name
        target = self._lookup(obj, name)
        if target is not None:
            target = _unshadow(target)
            if target.path in self.rendered:
                return f"[`{text}`][{target.path}]"
        return f"`{text}`"
