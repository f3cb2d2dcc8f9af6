"""PDDL text as nested forms: each word and each parenthesised form with the line it is on.

:func:`forms` reads without recursion and refuses, in one line naming the file and the line,
unbalanced parentheses, text outside the definition and forms nested deeper than
:data:`MAX_DEPTH`.
"""

from __future__ import annotations

import os
import re

from symbolic.model import PddlError
from symbolic.pddl_read import blank_comments

PathLike = str | os.PathLike[str]
MAX_DEPTH = 100  # STRIPS needs a handful of levels; a file nested deeper is not PDDL anyone wrote by hand
_TOKEN = re.compile(r"[()]|[^\s()]+")


class Word(str):
    """A word of a PDDL file, with the line it is on."""

    line: int


class Form(list):
    """A parenthesised form of a PDDL file, with the line it opens on."""

    line: int


def _word(text: str, line: int) -> Word:
    w = Word(text)
    w.line = line
    return w


def forms(text: str, path: PathLike) -> Form:
    """The one top-level form of ``text`` (comments left out, lower-cased), or a :class:`PddlError`."""
    code = blank_comments(text)
    stack: list[Form] = []
    top: Form | None = None
    line, last = 1, 0
    for match in _TOKEN.finditer(code):
        line += code.count("\n", last, match.start())
        last = match.start()
        token = match[0]
        if top is not None:
            raise PddlError(f"{path}:{line}: text after the end of the definition (unbalanced parentheses?)")
        if token == "(":
            if len(stack) >= MAX_DEPTH:
                raise PddlError(f"{path}:{line}: forms nested deeper than {MAX_DEPTH} levels")
            form = Form()
            form.line = line
            if stack:
                stack[-1].append(form)
            stack.append(form)
        elif token == ")":
            if not stack:
                raise PddlError(f"{path}:{line}: ')' closes nothing (unbalanced parentheses)")
            done = stack.pop()
            if not stack:
                top = done
        elif not stack:
            raise PddlError(f"{path}:{line}: {token!r} outside the definition")
        else:
            stack[-1].append(_word(token, line))
    if stack:
        raise PddlError(f"{path}:{stack[-1].line}: '(' is never closed (unbalanced parentheses)")
    if top is None:
        raise PddlError(f"{path}: the file holds no PDDL definition")
    return top


def _fail(path: PathLike, node: object, message: str) -> PddlError:
    line = getattr(node, "line", None)
    return PddlError(f"{path}{':' + str(line) if line else ''}: {message}")
