"""Old import paths that keep working, with a :class:`DeprecationWarning` (see CHANGELOG.md)."""

from __future__ import annotations

import importlib
import sys
import warnings


def moved_module(old: str, new: str) -> None:
    """Make module ``old`` an alias of ``new``: call it from the old module's body.

    The import system returns whatever ``sys.modules[old]`` holds once the old module has
    run, so ``import old`` and ``from old import name`` both give the new module.
    """
    warnings.warn(f"{old} has moved to {new}; import it from there", DeprecationWarning, 3)
    sys.modules[old] = importlib.import_module(new)


def moved_name(old: str, name: str, new: str):
    """Return ``new.name`` for a module-level ``__getattr__`` of ``old``, with a warning."""
    warnings.warn(
        f"{old}.{name} has moved to {new}.{name}; import it from there", DeprecationWarning, 3
    )
    return getattr(importlib.import_module(new), name)


def ignored_argument(name: str, why: str, stacklevel: int = 3) -> None:
    """Warn that argument ``name`` no longer has an effect; call it where it is accepted.

    ``stacklevel`` counts from this function (3: the caller of the function that calls it).
    """
    warnings.warn(f"{name} has no effect ({why}); stop passing it", DeprecationWarning, stacklevel)


def renamed_attribute(old: str, new: str) -> property:
    """A read-only property ``old`` that returns attribute ``new``, with a warning.

    Put it in the class body: ``gap = renamed_attribute("gap", "gap_first_order")``.
    """

    def get(self):
        warnings.warn(
            f"{type(self).__name__}.{old} has been renamed {new}; use that", DeprecationWarning, 2
        )
        return getattr(self, new)

    return property(get, doc=f"Deprecated alias of :attr:`{new}`.")
