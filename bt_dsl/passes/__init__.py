"""Passes over the model: pure functions from model to model, or to diagnostics.

`analyse` runs them in order (resolve names and types, expand the tree, lint) and returns
the completed mission with every diagnostic found, sorted by position.
"""

from __future__ import annotations

from bt_dsl.errors import Diagnostic
from bt_dsl.model import Mission
from bt_dsl.passes.expand import expand
from bt_dsl.passes.lint import lint
from bt_dsl.passes.resolve import ConstOverride, Resolver

__all__ = ["ConstOverride", "analyse"]


def analyse(mission: Mission,
            overrides: dict[str, ConstOverride] | None = None) -> tuple[Mission, list[Diagnostic]]:
    """Resolve, expand and lint a built mission; `overrides`: constants' values given at
    compile time (`-D NAME=VALUE`), which replace the file's before anything reads them."""
    resolver = Resolver(mission, overrides)
    resolved = resolver.run()
    expanded, used = expand(resolved, resolver)
    diags = list(resolver.diags)
    if not any(d.is_error for d in diags):
        diags += lint(expanded, resolver.reads_by_anyone, used)
    return expanded, sorted(_dedupe(diags), key=Diagnostic.sort_key)


def _dedupe(diags: list[Diagnostic]) -> list[Diagnostic]:
    seen, out = set(), []
    for d in diags:
        key = (d.code, d.message, d.span)
        if key not in seen:
            seen.add(key)
            out.append(d)
    return out
