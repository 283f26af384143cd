"""Option groups: options defined once and given to several commands by a decorator.

A group is a dict of ``typer.Option`` objects keyed by parameter name, with their types; the
decorator adds them to a command's signature (so typer shows and parses them) and hands the
parsed values to the command as one dict, which the command passes on whole (for example as
the keyword arguments of the library call that the group configures).
"""

from __future__ import annotations

import functools
import inspect

__all__ = ["option_group"]


def option_group(group: str, options: dict, types: dict):
    """Make a decorator that gives a command a group of options defined once.

    The options (``typer.Option`` objects keyed by parameter name, annotated by ``types``)
    are added to the command's signature before its ``config`` parameter (else before
    ``as_json``, else at the end); the command receives them as one dict, the keyword
    ``group``. Groups stack: each decorator takes its own dict parameter out of the signature
    typer sees.
    """
    def decorate(fn):
        sig = inspect.signature(fn, eval_str=True)
        own = [p for p in sig.parameters.values() if p.name != group]
        extra = [inspect.Parameter(name, inspect.Parameter.POSITIONAL_OR_KEYWORD,
                                   default=options[name], annotation=t)
                 for name, t in types.items()]
        names = [p.name for p in own]
        at = next((names.index(n) for n in ("config", "as_json") if n in names), len(own))

        @functools.wraps(fn)
        def wrapper(**kwargs):
            values = {name: kwargs.pop(name) for name in types}
            return fn(**kwargs, **{group: values})

        params = own[:at] + extra + own[at:]
        wrapper.__signature__ = sig.replace(parameters=params)
        wrapper.__annotations__ = {p.name: p.annotation for p in params}
        del wrapper.__wrapped__  # typer must see the new signature, not the wrapped one
        return wrapper

    return decorate
