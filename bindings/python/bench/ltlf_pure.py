"""A pure-Python LTLf evaluator (with past operators, Kleene three-valued),
written for this project as the baseline of ``bench_verify.py`` and as an
independent oracle in the tests.

It reads PanelShield's formula syntax (flloat / LTLf2DFA operators and
precedence, plus past, weak and bounded operators) and evaluates a formula
on a finite trace of dicts ``{atom text: True | False | None}``.

Two evaluators:

* ``holds_recursive`` — flloat-style: ``truth(node, i)`` recurses over the
  formula and the positions with no memoisation, as flloat's ``truth``
  methods do (quadratic or worse on nested temporal operators);
* ``holds_dp`` — every subformula's values at every position, bottom-up,
  in linear time (backward and forward recurrences).
"""

from __future__ import annotations

import re
from typing import Dict, List, Optional, Sequence

Tri = Optional[bool]  # None = unknown

KEYWORDS = {
    "true", "false", "last", "end", "True", "False", "Last", "End",
    "TRUE", "FALSE", "LAST", "END",
    "X", "WX", "N", "F", "G", "U", "R", "W", "M", "Y", "Z", "WY", "O", "H", "S", "T",
}
_TOKEN = re.compile(
    r"\s*(?:(?P<num>\d+(?:\.\d+)?)|(?P<word>[A-Za-z_][A-Za-z0-9_]*)"
    r"|(?P<op><->|->|&&|\|\||==|!=|<=|>=|<>|\[\]|[!~&|()<>\[\],%/-]))"
)


def _lex(src: str) -> List[str]:
    out, pos = [], 0
    src = src.rstrip()
    while pos < len(src):
        m = _TOKEN.match(src, pos)
        if not m or m.end() == pos:
            raise ValueError(f"unexpected character at {pos}: {src[pos:pos + 10]!r}")
        out.append(m.group(m.lastgroup))
        pos = m.end()
    return out


def _num_text(s: str, neg: bool) -> str:
    x = float(s)
    if neg:
        x = -x
    if x == 0:
        return "0"
    return str(int(x)) if x == int(x) and abs(x) < 1e15 else repr(x)


class _Parser:
    def __init__(self, src: str):
        self.t = _lex(src)
        self.i = 0

    def peek(self, k: int = 0) -> Optional[str]:
        j = self.i + k
        return self.t[j] if j < len(self.t) else None

    def eat(self, tok: Optional[str] = None) -> str:
        cur = self.peek()
        if cur is None or (tok is not None and cur != tok):
            raise ValueError(f"expected {tok!r}, found {cur!r}")
        self.i += 1
        return cur

    def parse(self):
        f = self.formula()
        if self.peek() is not None:
            raise ValueError(f"unexpected {self.peek()!r}")
        return f

    def formula(self):
        a = self.imp()
        if self.peek() == "<->":
            self.eat()
            a = ("<->", a, self.imp())
        return a

    def imp(self):
        a = self.or_()
        while self.peek() == "->":
            self.eat()
            a = ("->", a, self.or_())
        return a

    def or_(self):
        a = self.and_()
        while self.peek() in ("|", "||"):
            self.eat()
            a = ("|", a, self.and_())
        return a

    def and_(self):
        a = self.until()
        while self.peek() in ("&", "&&"):
            self.eat()
            a = ("&", a, self.until())
        return a

    def bounds(self):
        if self.peek() == "[" and self.peek(1) != "]":
            self.eat("[")
            lo = int(self.eat())
            self.eat(",")
            hi = int(self.eat())
            self.eat("]")
            return (lo, hi)
        return None

    def until(self):
        a = self.release()
        op = self.peek()
        if op in ("U", "W", "S"):
            self.eat()
            b = self.bounds() if op == "U" else None
            rhs = self.until()
            return ("U[]", a, rhs, b) if b else (op, a, rhs)
        return a

    def release(self):
        a = self.unary()
        if self.peek() in ("R", "M", "T"):
            op = self.eat()
            return (op, a, self.release())
        return a

    def unary(self):
        tok = self.peek()
        if tok in ("!", "~"):
            self.eat()
            return ("!", self.unary())
        if tok in ("X", "WX", "N", "Y", "Z", "WY"):
            self.eat()
            op = {"N": "WX", "WY": "Z"}.get(tok, tok)
            return (op, self.unary())
        if tok in ("F", "G", "O", "H", "<>", "[]"):
            self.eat()
            op = {"<>": "F", "[]": "G"}.get(tok, tok)
            b = self.bounds() if tok in ("F", "G", "O", "H") else None
            sub = self.unary()
            return (op + "[]", sub, b) if b else (op, sub)
        return self.primary()

    def primary(self):
        tok = self.eat()
        if tok == "(":
            f = self.formula()
            self.eat(")")
            return f
        low = tok.lower()
        if low in ("true", "false", "last", "end") and tok in KEYWORDS:
            return (low,)
        if not re.fullmatch(r"[a-z_][a-z0-9_]*", tok) or tok in KEYWORDS:
            raise ValueError(f"expected a formula, found {tok!r}")
        if self.peek() in ("==", "!=", "<", "<=", ">", ">="):
            op = self.eat()
            neg = False
            if self.peek() == "-":
                self.eat()
                neg = True
            v = self.eat()
            if re.fullmatch(r"\d+(\.\d+)?", v):
                text = _num_text(v, neg)
                unit = self.unit()
                if unit:
                    text += " " + unit
            else:
                text = v
            return ("atom", f"{tok} {op} {text}")
        return ("atom", tok)

    def unit(self) -> str:
        tok = self.peek()
        if tok == "%" or (tok is not None and re.fullmatch(r"[A-Za-z_]\w*", tok) and tok not in KEYWORDS):
            parts = [self.eat()]
            while self.peek() == "/" and self.peek(1) is not None:
                self.eat()
                parts.append("/" + self.eat())
            return "".join(parts)
        return ""


def parse(src: str):
    """The formula as nested tuples."""
    return _Parser(src).parse()


# --------------------------------------------------------------- Kleene logic

def _and(a: Tri, b: Tri) -> Tri:
    if a is False or b is False:
        return False
    if a is None or b is None:
        return None
    return True


def _or(a: Tri, b: Tri) -> Tri:
    if a is True or b is True:
        return True
    if a is None or b is None:
        return None
    return False


def _not(a: Tri) -> Tri:
    return None if a is None else not a


def _all(vals) -> Tri:
    out: Tri = True
    for v in vals:
        out = _and(out, v)
        if out is False:
            return False
    return out


def _any(vals) -> Tri:
    out: Tri = False
    for v in vals:
        out = _or(out, v)
        if out is True:
            return True
    return out


# --------------------------------------------------------------- flloat-style

def truth(f, trace: Sequence[Dict[str, Tri]], i: int) -> Tri:
    """The value of ``f`` at position ``i``, by direct recursion."""
    n = len(trace)
    op = f[0]
    if op == "atom":
        return trace[i][f[1]]
    if op == "true":
        return True
    if op == "false" or op == "end":
        return False
    if op == "last":
        return i == n - 1
    if op == "!":
        return _not(truth(f[1], trace, i))
    if op == "&":
        return _and(truth(f[1], trace, i), truth(f[2], trace, i))
    if op == "|":
        return _or(truth(f[1], trace, i), truth(f[2], trace, i))
    if op == "->":
        return _or(_not(truth(f[1], trace, i)), truth(f[2], trace, i))
    if op == "<->":
        a, b = truth(f[1], trace, i), truth(f[2], trace, i)
        return _and(_or(_not(a), b), _or(a, _not(b)))
    if op == "X":
        return truth(f[1], trace, i + 1) if i + 1 < n else False
    if op == "WX":
        return truth(f[1], trace, i + 1) if i + 1 < n else True
    if op == "Y":
        return truth(f[1], trace, i - 1) if i > 0 else False
    if op == "Z":
        return truth(f[1], trace, i - 1) if i > 0 else True
    if op == "F":
        return _any(truth(f[1], trace, j) for j in range(i, n))
    if op == "G":
        return _all(truth(f[1], trace, j) for j in range(i, n))
    if op == "O":
        return _any(truth(f[1], trace, j) for j in range(0, i + 1))
    if op == "H":
        return _all(truth(f[1], trace, j) for j in range(0, i + 1))
    if op == "U":
        return _any(
            _and(truth(f[2], trace, j), _all(truth(f[1], trace, k) for k in range(i, j)))
            for j in range(i, n)
        )
    if op == "R":
        return _all(
            _or(truth(f[2], trace, j), _any(truth(f[1], trace, k) for k in range(i, j)))
            for j in range(i, n)
        )
    if op == "W":
        return truth(("R", f[2], ("|", f[1], f[2])), trace, i)
    if op == "M":
        return truth(("U", f[2], ("&", f[1], f[2])), trace, i)
    if op == "S":
        return _any(
            _and(truth(f[2], trace, j), _all(truth(f[1], trace, k) for k in range(j + 1, i + 1)))
            for j in range(0, i + 1)
        )
    if op == "T":
        return _all(
            _or(truth(f[2], trace, j), _any(truth(f[1], trace, k) for k in range(j + 1, i + 1)))
            for j in range(0, i + 1)
        )
    if op in ("F[]", "G[]"):
        lo, hi = f[2]
        window = range(i + lo, min(i + hi, n - 1) + 1)
        vals = (truth(f[1], trace, j) for j in window)
        return _any(vals) if op == "F[]" else _all(vals)
    if op in ("O[]", "H[]"):
        lo, hi = f[2]
        window = range(max(0, i - hi), i - lo + 1)
        vals = (truth(f[1], trace, j) for j in window)
        return _any(vals) if op == "O[]" else _all(vals)
    if op == "U[]":
        lo, hi = f[3]
        return _any(
            _and(truth(f[2], trace, j), _all(truth(f[1], trace, k) for k in range(i, j)))
            for j in range(i + lo, min(i + hi, n - 1) + 1)
        )
    raise ValueError(f"unknown operator {op!r}")


def holds_recursive(formula, trace: Sequence[Dict[str, Tri]]) -> Tri:
    """flloat-style: the value at step 0 by direct recursion."""
    f = parse(formula) if isinstance(formula, str) else formula
    if not trace:
        raise ValueError("empty trace")
    return truth(f, trace, 0)


# --------------------------------------------------------------- linear time

def values(f, trace: Sequence[Dict[str, Tri]]) -> List[Tri]:
    """The value of ``f`` at every position, bottom-up."""
    n = len(trace)
    op = f[0]
    if op == "atom":
        key = f[1]
        return [s[key] for s in trace]
    if op == "true":
        return [True] * n
    if op in ("false", "end"):
        return [False] * n
    if op == "last":
        return [i == n - 1 for i in range(n)]
    if op == "!":
        return [_not(v) for v in values(f[1], trace)]
    if op in ("&", "|", "->", "<->"):
        a, b = values(f[1], trace), values(f[2], trace)
        if op == "&":
            return [_and(x, y) for x, y in zip(a, b)]
        if op == "|":
            return [_or(x, y) for x, y in zip(a, b)]
        if op == "->":
            return [_or(_not(x), y) for x, y in zip(a, b)]
        return [_and(_or(_not(x), y), _or(x, _not(y))) for x, y in zip(a, b)]
    if op in ("X", "WX"):
        a = values(f[1], trace)
        return a[1:] + [op == "WX"]
    if op in ("Y", "Z"):
        a = values(f[1], trace)
        return [op == "Z"] + a[:-1]
    if op in ("F", "G"):
        a = values(f[1], trace)
        out: List[Tri] = [None] * n
        acc: Tri = op == "G"
        comb = _or if op == "F" else _and
        for i in range(n - 1, -1, -1):
            acc = comb(a[i], acc)
            out[i] = acc
        return out
    if op in ("O", "H"):
        a = values(f[1], trace)
        out = [None] * n
        acc = op == "H"
        comb = _or if op == "O" else _and
        for i in range(n):
            acc = comb(a[i], acc)
            out[i] = acc
        return out
    if op in ("U", "R", "W", "M"):
        if op == "W":
            return values(("R", f[2], ("|", f[1], f[2])), trace)
        if op == "M":
            return values(("U", f[2], ("&", f[1], f[2])), trace)
        a, b = values(f[1], trace), values(f[2], trace)
        out = [None] * n
        nxt: Tri = op == "R"
        for i in range(n - 1, -1, -1):
            if op == "U":
                nxt = _or(b[i], _and(a[i], nxt))
            else:
                nxt = _and(b[i], _or(a[i], nxt))
            out[i] = nxt
        return out
    if op in ("S", "T"):
        a, b = values(f[1], trace), values(f[2], trace)
        out = [None] * n
        prev: Tri = op == "T"
        for i in range(n):
            if op == "S":
                prev = _or(b[i], _and(a[i], prev))
            else:
                prev = _and(b[i], _or(a[i], prev))
            out[i] = prev
        return out
    if op in ("F[]", "G[]", "O[]", "H[]"):
        a = values(f[1], trace)
        lo, hi = f[2]
        comb = _any if op in ("F[]", "O[]") else _all
        if op in ("F[]", "G[]"):
            return [comb(a[j] for j in range(i + lo, min(i + hi, n - 1) + 1)) for i in range(n)]
        return [comb(a[j] for j in range(max(0, i - hi), i - lo + 1)) for i in range(n)]
    if op == "U[]":
        a, b = values(f[1], trace), values(f[2], trace)
        lo, hi = f[3]
        return [
            _any(
                _and(b[j], _all(a[k] for k in range(i, j)))
                for j in range(i + lo, min(i + hi, n - 1) + 1)
            )
            for i in range(n)
        ]
    raise ValueError(f"unknown operator {op!r}")


def holds_dp(formula, trace: Sequence[Dict[str, Tri]]) -> Tri:
    """The value at step 0, every subformula evaluated once per position."""
    f = parse(formula) if isinstance(formula, str) else formula
    if not trace:
        raise ValueError("empty trace")
    return values(f, trace)[0]
