"""pydantic's validation errors as :class:`~sim.scenario.errors.Issue` s.

Each error's location is walked through the models from the root (union tags dropped, list
items kept as indices) to the field path of the YAML, and its message rewritten as
``got VALUE; allowed: WHAT``.
"""

from __future__ import annotations

import difflib
import types
from collections.abc import Sequence
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel, Tag, ValidationError
from pydantic_core import ErrorDetails

from sim.scenario.errors import FieldPath, Issue, Where, fmt, more, ordered
from sim.scenario.fields import HEX_PATTERN

__all__ = ["MAX_ISSUES", "allowed_text", "issues", "nearest_key"]

#: Most schema errors reported one by one; the rest are counted (a large bad document can
#: hold a hundred thousand, all alike).
MAX_ISSUES = 50


def _is_union(tp: Any) -> bool:
    return get_origin(tp) in (Union, types.UnionType)


def _strip(tp: Any) -> Any:
    """Remove Annotated wrappers and Optional."""
    while True:
        if get_origin(tp) is Annotated:
            tp = get_args(tp)[0]
        elif _is_union(tp) and len([m for m in get_args(tp) if m is not type(None)]) == 1:
            tp = next(m for m in get_args(tp) if m is not type(None))
        else:
            return tp


def _is_model(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _member(tp: Any, tag: Any) -> Any:
    """The member of a tagged union selected by ``tag`` (None if there is none)."""
    for m in get_args(tp):
        meta = get_args(m)[1:] if get_origin(m) is Annotated else ()
        if any(isinstance(x, Tag) and x.tag == tag for x in meta):
            return m
        sm = _strip(m)
        if _is_model(sm):
            for f in sm.model_fields.values():
                if get_origin(f.annotation) is Literal and tag in get_args(f.annotation):
                    return m
    return None


def _union_tags(tp: Any) -> list[Any]:
    out: list[Any] = []
    for m in get_args(tp):
        sm = _strip(m)
        if _is_model(sm):
            for f in sm.model_fields.values():
                if get_origin(f.annotation) is Literal:
                    out.extend(get_args(f.annotation))
                    break
    return out


def _walk(root: type[BaseModel], loc: Sequence[str | int]) -> tuple[FieldPath, Any, Any]:
    """Map a pydantic error location to (field path, enclosing model, type at the end).

    Union tags are dropped from the path; ``[key]`` (a dict key error) is skipped.
    """
    tp: Any = root
    parent: Any = None
    path: list[str | int] = []
    for el in loc:
        if el == "[key]":
            continue
        tp = _strip(tp)
        if _is_model(tp):
            parent = tp
            path.append(el)
            field = tp.model_fields.get(el) if isinstance(el, str) else None
            tp = field.annotation if field is not None else None
        elif get_origin(tp) in (list, tuple) and isinstance(el, int):
            args = get_args(tp)
            path.append(el)
            tp = args[0] if len(args) == 1 or (len(args) == 2 and args[1] is Ellipsis) else (
                args[el] if el < len(args) else None)
        elif get_origin(tp) is dict:
            path.append(el)
            tp = get_args(tp)[1]
        elif _is_union(tp):
            tp = _member(tp, el)  # a tag: not part of the path
        else:
            path.append(el)
            tp = None
    return tuple(path), parent, _strip(tp) if tp is not None else None


def _lookup(data: Any, path: Sequence[str | int]) -> Any:
    for el in path:
        try:
            data = data[el]
        except (KeyError, IndexError, TypeError):
            return None
    return data


def allowed_text(msg: str) -> str:
    """pydantic's message without its ``Value error, `` / ``Input should be `` prefix."""
    for prefix in ("Value error, ", "Input should be "):
        if msg.startswith(prefix):
            msg = msg[len(prefix):]
    return msg


def nearest_key(key: str | int, model: Any, swap: str | None = None) -> str | None:
    """The field of ``model`` an unknown ``key`` most likely stands for: difflib's closest
    match above its 0.6 similarity cut-off, else ``swap`` (the one required key its block
    lacks, when the key is the block's one unknown key: ``rows`` given for ``cols``), else
    None."""
    if not isinstance(key, str) or not _is_model(model):
        return None
    near = difflib.get_close_matches(key, list(model.model_fields), n=1)
    return near[0] if near else swap


def _swaps(root: type[BaseModel], errors: Sequence[ErrorDetails],
           prefix: tuple[str, ...]) -> dict[FieldPath, str]:
    """The required key a block lacks, by the block's field path, for every block with one
    unknown key and one missing key: the unknown key was given in its place."""
    missing: dict[FieldPath, list[str]] = {}
    unknown: dict[FieldPath, int] = {}
    for e in errors:
        path = _walk(root, prefix + tuple(e["loc"]))[0]
        if path and isinstance(path[-1], str) and e["type"] == "missing":
            missing.setdefault(path[:-1], []).append(path[-1])
        elif path and e["type"] == "extra_forbidden":
            unknown[path[:-1]] = unknown.get(path[:-1], 0) + 1
    return {block: keys[0] for block, keys in missing.items()
            if len(keys) == 1 and unknown.get(block) == 1}


def _replaced(root: type[BaseModel], errors: Sequence[ErrorDetails], prefix: tuple[str, ...],
              swaps: dict[FieldPath, str]) -> set[FieldPath]:
    """The field paths of the required keys an unknown key stands for: their "missing"
    error repeats the unknown key's (which names the key meant)."""
    out: set[FieldPath] = set()
    for e in errors:
        if e["type"] == "extra_forbidden":
            path, parent, _ = _walk(root, prefix + tuple(e["loc"]))
            near = nearest_key(path[-1], parent, swaps.get(path[:-1]))
            if near is not None:
                out.add((*path[:-1], near))
    return out


def _message(root: type[BaseModel], e: ErrorDetails, data: Any, prefix: tuple[str, ...],
             swaps: dict[FieldPath, str]) -> tuple[FieldPath, str]:
    """The field path and the ``got ...; allowed: ...`` message of one pydantic error
    (``swaps``: see :func:`_swaps`)."""
    loc = prefix + tuple(e["loc"])
    path, parent, tp = _walk(root, loc)
    kind, ctx, value = e["type"], e.get("ctx") or {}, e.get("input")
    if kind == "rectform":
        return path + tuple(ctx.get("at", ())), \
            f"got {fmt(ctx.get('got'))}; allowed: {ctx.get('allowed')}"
    if kind == "extra_forbidden":
        keys = ", ".join(parent.model_fields) if parent is not None else "?"
        near = nearest_key(path[-1], parent, swaps.get(path[:-1]))
        hint = f" (did you mean {near!r}?)" if near is not None else ""
        return path, f"unknown key {path[-1]!r}{hint}; allowed keys: {keys}"
    if kind == "invalid_key":
        return path, f"got key {fmt(value)}; allowed: string keys"
    if kind == "missing" and path and isinstance(path[-1], int):
        seq = _lookup(data, path[:-1])
        want = len(get_args(_strip(_walk(root, loc[:-1])[2]) or ())) or "more"
        return path[:-1], f"got {fmt(seq)}; allowed: a list of {want} items"
    if kind == "missing":
        return path, f"missing required key {path[-1]!r}"
    if kind in ("union_tag_not_found", "union_tag_invalid"):
        key = str(ctx.get("discriminator", "'?'")).strip("'")
        tags = ctx.get("expected_tags") or ", ".join(repr(t) for t in _union_tags(tp))
        if kind == "union_tag_not_found":
            return (*path, key), f"missing required key {key!r}; allowed: {tags}"
        return (*path, key), f"got {fmt(ctx.get('tag'))}; allowed: {tags}"
    if kind in ("model_type", "model_attributes_type", "dict_type") and _is_model(tp):
        return path, f"got {fmt(value)}; allowed: a mapping with the keys " + \
            ", ".join(tp.model_fields)
    if kind in ("too_short", "too_long") and ctx.get("field_type") == "Tuple":
        n = ctx.get("max_length", ctx.get("min_length"))
        return path, f"got {fmt(value)}; allowed: a list of {n} items"
    if kind == "tuple_type" and get_origin(tp) is tuple:
        return path, f"got {fmt(value)}; allowed: a list of {len(get_args(tp))} items"
    if kind == "list_type":
        return path, f"got {fmt(value)}; allowed: a list"
    if kind == "string_pattern_mismatch" and ctx.get("pattern") == HEX_PATTERN:
        return path, f"got {fmt(value)}; allowed: a colour '#rrggbb' (hex digits)"
    return path, f"got {fmt(value)}; allowed: {allowed_text(e['msg'])}"


def issues(err: ValidationError, data: Any, at: Where, root: type[BaseModel],
           prefix: tuple[str, ...] = ()) -> list[Issue]:
    """One Issue per pydantic error, in line order (the first :data:`MAX_ISSUES`, then how
    many more); no "missing" error for a required key that an unknown key misspells.

    Parameters
    ----------
    err : pydantic.ValidationError
        The errors.
    data : Any
        What the scenario holds (the parsed YAML), to quote short lists.
    at : Where
        Source and line map.
    root : type of BaseModel
        The model of a whole scenario; error locations are walked from it.
    prefix : tuple of str
        Path of the validated model under ``root`` (``("video",)`` for a ``Video``).
    """
    errors = err.errors(include_url=False)
    swaps = _swaps(root, errors, prefix)
    replaced = _replaced(root, errors, prefix, swaps)
    found = [at.issue(*_message(root, e, data, prefix, swaps), "schema") for e in errors
             if not (e["type"] == "missing"
                     and _walk(root, prefix + tuple(e["loc"]))[0] in replaced)]
    out = list(ordered(found)[:MAX_ISSUES])
    if len(found) > MAX_ISSUES:
        out.append(more(at, prefix, out, len(found) - MAX_ISSUES, "schema errors", "schema"))
    return out
