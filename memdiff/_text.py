"""Docstring lines as plain ASCII text, for the command line: reST roles, ``literals``, *emphasis*,
LaTeX formulas and Greek letters made readable in any terminal."""

from __future__ import annotations

import re

__all__ = ["one_line", "plain_text"]


def one_line(text) -> str:
    """A message as one line: a multi-line message (scipy's, numpy's) is joined, not cut (a cut
    one can end inside a parenthesis).

    >>> one_line("a (b\\n  c) d\\n")
    'a (b c) d'
    """
    return " ".join(str(text).split())


#: Greek letters in docstrings, spelled out (the listing is ASCII, whatever the terminal's encoding)
_GREEK_LETTERS = dict(zip("αβγδεζηθκλμνξπρστφχψωΓΔΘΛΞΠΣΦΨΩ",
                          "alpha beta gamma delta epsilon zeta eta theta kappa lambda mu nu xi pi rho sigma tau phi chi "
                          "psi omega Gamma Delta Theta Lambda Xi Pi Sigma Phi Psi Omega".split()))


def _group(text: str) -> str:
    """``text`` as an operand of ``/``: in parentheses unless it is a single token."""
    return text if re.fullmatch(r"[\w.]+(\([^()]*\))?", text) else f"({text})"


def _plain_math(tex: str) -> str:
    """A LaTeX formula as readable ASCII: ``\frac{a}{b}`` -> a/b, ``e^{x}`` -> exp(x), ``\beta`` -> beta."""
    s = re.sub(r"\\[,;:! ]|\\q?quad\b", " ", tex)
    s = re.sub(r"\\(?:left|right|mathrm|mathcal|text|operatorname)\b", "", s)
    s = re.sub(r"\\partial_(\w)\s*(\w)", r"d\2/d\1", s)
    # a command glued to what precedes it ("2D\\delta") gets a space, not one after _ or ^
    s = re.sub(r"\\([A-Za-z]+)", lambda m: (" " if m.start() and (s[m.start() - 1].isalnum() or s[m.start() - 1] == ")")
                                              else "") + m[1], s)
    while True:
        t = re.sub(r"frac\{([^{}]*)\}\{([^{}]*)\}", lambda m: f" {_group(m[1].strip())}/{_group(m[2].strip())} ", s)
        t = re.sub(r"\be\^\{([^{}]*)\}", r"exp(\1)", t)
        t = re.sub(r"\^\{([^{}]*)\}", lambda m: "^" + _group(m[1].strip()), t)
        t = re.sub(r"_\{([^{}]*)\}", r"_\1", t)
        if t == s:
            break
        s = t
    s = s.replace("{", "").replace("}", "")
    return re.sub(r"\s+", " ", s).strip()


def plain_text(text: str) -> str:
    """A docstring line without reST markup: roles, ``literals``, *emphasis*, Greek letters."""
    text = re.sub(r":math:`([^`]*)`", lambda m: _plain_math(m[1]), text)
    text = re.sub(r":[a-z]+(?::[a-z]+)?:`~?([^`]*)`", lambda m: m[1].split(".")[-1] if m[0].find("~") >= 0 else m[1], text)
    text = re.sub(r"``([^`]*)``", r"\1", text)
    text = re.sub(r"(?<!\w)\*([^*\s][^*]*)\*(?!\w)", r"\1", text)
    text = "".join(_GREEK_LETTERS.get(ch, ch) for ch in text)
    return re.sub(r"\s+", " ", text).strip()
