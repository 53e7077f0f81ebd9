"""A parser for the SPICE subset of DC diode circuits.

The format (see ``docs/circuits.md``)::

    Half-wave rectifier          <- optional title line (see ``parse_netlist``)
    * a comment line
    V1 in 0 DC 5                 ; an inline comment
    D1 in out DMOD
    R1 out 0 1kOhm
    + ; a continuation line may follow with '+'
    .model DMOD D(VF=0.7 RON=0.05)
    .end

Cards: ``R name n1 n2 value``, ``V name n+ n- [DC] value``,
``I name n+ n- [DC] value``, ``D name anode cathode model`` and
``.model name D(VF=.. RON=..)`` (both default to 0, the ideal diode).
Keywords, element names and node names are case-insensitive in the ASCII
letters, as in SPICE (``ß`` and ``ss`` stay two names); node ``0`` (also
``gnd``) is ground. Numbers take SPICE's scale suffixes
(``t g meg k m mil u n p f``, case-insensitive, so ``M`` is milli and
``MEG`` mega) and ignore trailing letters, as SPICE does (``1kOhm``,
``5V``, ``2mA``). Analysis and output cards (``.op``, ``.dc``, ``.print``,
``.options``, ``.save``, ``.probe``, ``.control`` ... ``.endc``) are
accepted and ignored; ``.end`` ends the netlist. ``.title text`` sets the
title to the rest of its line as written (``;`` and ``$`` included, as in
ngspice); :meth:`Circuit.to_netlist` writes the title that way, after a
comment line, so that it reads back whatever the title says and whichever
``title`` rule the reader applies. Everything else raises
:class:`~binlin.ProblemError` naming the line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from decimal import MAX_EMAX, MIN_EMIN, Context, Decimal
from typing import TYPE_CHECKING

from ..errors import ProblemError
from .elements import (
    CurrentSource,
    Diode,
    DiodeModel,
    Resistor,
    VoltageSource,
    check_flag,
    check_line,
    fold,
    is_ground,
    where,
)
from .mna import node_key

if TYPE_CHECKING:
    from .circuit import Circuit

__all__ = ["parse_value", "parse_netlist", "SCALE_SUFFIXES"]

#: SPICE scale factors as decimal text, so that a suffixed number is scaled
#: exactly (``10u`` is the float nearest 1e-5, as ``10e-6`` is); ``meg`` and
#: ``mil`` are tested before the one-letter ones
_DECIMAL_SCALE = {
    "meg": "1e6",
    "mil": "25.4e-6",
    "t": "1e12",
    "g": "1e9",
    "k": "1e3",
    "m": "1e-3",
    "u": "1e-6",
    "µ": "1e-6",
    "n": "1e-9",
    "p": "1e-12",
    "f": "1e-15",
}
#: SPICE scale factors; ``meg`` and ``mil`` are tested before the one-letter ones
SCALE_SUFFIXES = {k: float(v) for k, v in _DECIMAL_SCALE.items()}
#: a .title card: the rest of its line is the title, as written
_TITLE_CARD = re.compile(r"^\s*\.title(?:\s|$)", re.IGNORECASE | re.ASCII)

_NUMBER = re.compile(r"^([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)([A-Za-zµ]*)$", re.ASCII)
_IGNORED_CARDS = {
    ".op",
    ".dc",
    ".print",
    ".plot",
    ".options",
    ".option",
    ".save",
    ".probe",
    ".width",
}
_UNSUPPORTED_CARDS = {
    ".tran": "transient analysis",
    ".ac": "AC analysis",
    ".subckt": "subcircuits",
    ".include": "include files",
    ".inc": "include files",
    ".lib": "libraries",
    ".param": "parameters",
    ".ic": "initial conditions",
    ".nodeset": "node sets",
    ".func": "functions",
}
_ELEMENT_LETTERS = "RVID"
#: an element name as people write them: the letter, maybe a word, then a number (R1, Vin2, D_3)
_ELEMENT_NAME = re.compile(r"^[RVID][A-Za-z_]*\d\w*$", re.IGNORECASE | re.ASCII)
_NON_DC = {
    "ac",
    "sin",
    "pulse",
    "pwl",
    "exp",
    "sffm",
    "am",
    "trnoise",
    "trrandom",
    "distof1",
    "distof2",
}


def parse_value(
    token: str, line: int | None = None, name: str | None = None, what: str = "value"
) -> float:
    """A SPICE number: mantissa, optional exponent, optional scale suffix,
    then any unit letters (ignored).

    The suffixes are case-insensitive (``M`` is milli, ``MEG`` mega, as in
    SPICE; see :data:`SCALE_SUFFIXES`), and the suffixed value is the float
    nearest the exact decimal product (``10u`` is ``10e-6``).

    Parameters
    ----------
    token : str
        The number as written in a netlist (``"2.2k"``, ``"5V"``).
    line : int, optional
        The netlist line (1 or more), for error messages.
    name : str, optional
        The element or model the value belongs to, for error messages.
    what : str
        What the value is (``"resistance"``), for error messages.

    Returns
    -------
    float
        An exponent beyond the float range gives ``inf`` or ``0``, as
        ``float()`` does.

    Raises
    ------
    ProblemError
        If ``token`` is not a string or does not read as a number (the
        message names ``line`` and ``name`` when given), or a label is not
        what it must be: ``line`` a positive integer or None, ``name`` a
        string or None, ``what`` a string.

    Examples
    --------
    >>> parse_value("1kOhm"), parse_value("2.2MEG"), parse_value("3m"), parse_value("5V")
    (1000.0, 2200000.0, 0.003, 5.0)
    """
    # the labels word the messages: checked first, so that no message goes wrong
    check_line(line)
    if name is not None and not isinstance(name, str):
        raise ProblemError(
            f"name: the element named in messages, must be a str or None, got "
            f"{type(name).__name__} {name!r}"
        )
    if not isinstance(what, str):
        raise ProblemError(
            f"what: the quantity named in messages, must be a str, got "
            f"{type(what).__name__} {what!r}"
        )
    if not isinstance(token, str):
        raise ProblemError(
            f"{where(line, name)}token: parse_value reads a SPICE number written as text "
            f"(e.g. '1k'), got {type(token).__name__} {token!r}"
        )
    m = _NUMBER.match(token)
    if m is None:
        raise ProblemError(
            f"{where(line, name)}cannot read {what} {token!r} as a number "
            "(write e.g. 1000, 1e3, 1k, 2.2meg, 10m, 5V)"
        )
    mantissa, letters = m.groups()
    low = fold(letters)
    for suffix, factor in _DECIMAL_SCALE.items():
        if low.startswith(suffix):
            # the decimal product is exact at this precision (its digits are at
            # most those of the two factors), so the float is correctly rounded;
            # untrapped, an absurd exponent gives inf or 0 as float() would
            exact = Context(
                prec=len(mantissa) + len(factor), Emax=MAX_EMAX, Emin=MIN_EMIN, traps=[]
            )
            return float(exact.multiply(exact.create_decimal(mantissa), Decimal(factor)))
    return float(mantissa)


@dataclass(frozen=True)
class _Card:
    """One logical line: its tokens and the physical line it starts on."""

    tokens: tuple[str, ...]
    line: int
    text: str


def _strip_comment(raw: str) -> str:
    # ';' starts an inline comment anywhere; '$' only after whitespace (ngspice)
    s = raw.split(";", 1)[0]
    s = re.split(r"(?<=\s)\$", s, maxsplit=1)[0]
    return s.strip()


def _cards(text: str) -> list[_Card]:
    """The cards before ``.end``, without ``.control`` ... ``.endc`` blocks.

    The scan stops at ``.end``: what follows is ignored unread, so it cannot
    raise. A control block's lines (``+`` lines after its ``.endc``
    included) are commands for a SPICE front end, skipped as read.
    """
    cards: list[_Card] = []
    in_control = False
    # a '+' line continues the line before it, which may be a skipped control line
    continues_skipped = False
    for number, raw in enumerate(text.splitlines(), start=1):
        if not in_control and _TITLE_CARD.match(raw):
            # ';' and '$' are text in a title (as in ngspice), so any title reads back
            cards.append(_Card((".title",), number, raw.strip()))
            continues_skipped = False
            continue
        s = _strip_comment(raw)
        if not s or s.startswith("*"):
            continue
        if s.startswith("+") and not in_control:
            if continues_skipped:
                continue
            if not cards:
                raise ProblemError(
                    f"line {number}: a '+' continuation line with no card before it to continue"
                )
            prev = cards[-1]
            rest = s[1:].strip()
            cards[-1] = _Card(prev.tokens + _tokens(rest), prev.line, f"{prev.text} {rest}")
            continue
        tokens = _tokens(s)
        key = fold(tokens[0]) if tokens else ""
        if in_control or key == ".control":
            in_control = key != ".endc"
            continues_skipped = True
            continue
        if key == ".end":
            break
        if not tokens:
            raise ProblemError(f"line {number}: {s!r} is not a card (no name, nodes or values)")
        cards.append(_Card(tokens, number, s))
        continues_skipped = False
    if in_control:
        raise ProblemError("a .control block is not closed by .endc")
    return cards


def _tokens(s: str) -> tuple[str, ...]:
    # "VF = 0.7" and "(VF=0.7," read the same as "VF=0.7"
    s = re.sub(r"\s*=\s*", "=", s)
    return tuple(t for t in re.split(r"[\s,()]+", s) if t)


def _parse_model(card: _Card) -> DiodeModel:
    toks = card.tokens
    if len(toks) < 3:
        raise ProblemError(
            f"line {card.line}: .model needs a name and a type, e.g. .model DMOD D(VF=0.7 RON=0.05)"
        )
    name, kind = toks[1], toks[2]
    if fold(kind) != "d":
        raise ProblemError(
            f"line {card.line} ({name}): model type {kind!r} is not supported; only diode models "
            "(type D, parameters VF and RON) are"
        )
    params = {"vf": 0.0, "ron": 0.0}
    seen: set[str] = set()
    for tok in toks[3:]:
        key, eq, val = tok.partition("=")
        k = fold(key)
        if not eq or not val:
            raise ProblemError(
                f"line {card.line} ({name}): expected PARAM=value in the model, got {tok!r}"
            )
        if k not in params:
            raise ProblemError(
                f"line {card.line} ({name}): unknown diode model parameter {key!r}; binlin's "
                "diodes are piecewise linear with VF (forward voltage) and RON (on-resistance)"
            )
        if k in seen:
            raise ProblemError(f"line {card.line} ({name}): parameter {key!r} given twice")
        seen.add(k)
        params[k] = parse_value(val, card.line, name, what=key.upper())
    return DiodeModel(name, vf=params["vf"], ron=params["ron"], line=card.line)


def _expect(card: _Card, n: int, usage: str) -> None:
    toks = card.tokens
    name = toks[0]
    if len(toks) < n:
        missing = (
            ("first node", "second node", "value")[len(toks) - 1] if len(toks) <= 3 else "value"
        )
        raise ProblemError(f"{where(card.line, name)}missing {missing}; expected `{usage}`")
    if len(toks) > n:
        raise ProblemError(
            f"{where(card.line, name)}unexpected {' '.join(toks[n:])!r}; expected `{usage}`"
        )


def _source_value(card: _Card, usage: str) -> float:
    toks = card.tokens
    name = toks[0]
    rest = list(toks[3:])
    if rest and fold(rest[0]) == "dc":
        rest = rest[1:]
    elif rest and fold(rest[0]).startswith("dc="):
        rest = [rest[0][3:], *rest[1:]]
    if any(fold(t).split("=")[0] in _NON_DC for t in rest):
        raise ProblemError(
            f"{where(card.line, name)}only DC sources are supported; expected `{usage}`"
        )
    if not rest:
        raise ProblemError(f"{where(card.line, name)}missing value; expected `{usage}`")
    if len(rest) > 1:
        raise ProblemError(
            f"{where(card.line, name)}unexpected {' '.join(rest[1:])!r}; expected `{usage}`"
        )
    return parse_value(rest[0], card.line, name)


def _letter(name: str) -> str | None:
    """The element letter (``"R"``, ``"V"``, ``"I"``, ``"D"``) a name starts with, in
    either ASCII case, or None."""
    head = fold(name[:1])
    return head.upper() if head and head in fold(_ELEMENT_LETTERS) else None


def _element(card: _Card, models: dict[str, DiodeModel]):
    toks = card.tokens
    name = toks[0]
    letter = _letter(name)
    if letter is None:
        raise ProblemError(
            f"{where(card.line, name)}unknown element letter {name[0]!r}; binlin's DC diode "
            "circuits have R (resistor), V and I (DC sources) and D (diode)"
        )
    if len(toks) < 3:
        what = "nodes" if len(toks) == 1 else "second node"
        raise ProblemError(f"{where(card.line, name)}missing {what}; every element has two nodes")
    if letter == "R":
        usage = f"{name} n1 n2 resistance"
        _expect(card, 4, usage)
        return Resistor(
            name, toks[1], toks[2], parse_value(toks[3], card.line, name, "resistance"), card.line
        )
    if letter in "VI":
        cls = VoltageSource if letter == "V" else CurrentSource
        usage = f"{name} n+ n- [DC] {'voltage' if letter == 'V' else 'current'}"
        return cls(name, toks[1], toks[2], _source_value(card, usage), card.line)
    usage = f"{name} anode cathode MODEL"
    if len(toks) < 4:
        raise ProblemError(
            f"{where(card.line, name)}missing model name; expected `{usage}` with "
            "`.model MODEL D(VF=0.7 RON=0.05)` (VF=0 RON=0 is the ideal diode)"
        )
    _expect(card, 4, usage)
    model = models.get(fold(toks[3]))
    if model is None:
        raise ProblemError(
            f"{where(card.line, name)}no .model named {toks[3]!r}; declare "
            f"`.model {toks[3]} D(VF=.. RON=..)`"
        )
    return Diode(name, toks[1], toks[2], model, card.line)


def _has_value(card: _Card, letter: str, models: dict[str, DiodeModel]) -> bool:
    """Whether the token after the nodes is what the element takes there: a
    number; for a source also ``DC`` or a waveform keyword (``AC``, ``SIN``
    ...); for a diode a model the netlist declares."""
    token = card.tokens[3]
    if letter == "D":
        return fold(token) in models
    key = fold(token).split("=")[0]
    return (letter in "VI" and key in {"dc", *_NON_DC}) or _NUMBER.match(token) is not None


def _first_line_is_title(lines: list[str], first: int) -> bool:
    """Whether ``lines[first]``, the first non-blank line, is the title (the
    rule of ``parse_netlist(title=None)``).

    It is an element card, not the title, if its first token names an
    element of a known letter (``R``, ``V``, ``I``, ``D``; no digit needed:
    ``Vcc`` and ``Rload`` are names, as in SPICE) and the card, with its
    continuation lines, reads as one. If it does not read but looks like a
    card (a name with a number, ``R1``; both nodes ground or used by the
    cards below; or the element's kind of value after the nodes), its error
    is raised: taken as the title, a broken card would vanish from the
    circuit silently. Anything else is the title: plain words
    (``Diode clamp``), a line of punctuation, a line starting with ``+``
    (no card can). Comments and dot cards are not.
    """
    head = lines[first].strip()
    if head.startswith(("*", ".")):
        return False
    if head.startswith("+"):
        return True
    text = _strip_comment(head)
    if not text:  # an inline comment: nothing to take
        return False
    tokens = _tokens(text)
    letter = _letter(tokens[0]) if tokens else None
    if letter is None:
        return True
    cards = _cards("\n".join(lines))
    card, rest = cards[0], cards[1:]
    models = _collect_models(rest)  # declared below: a diode card names one
    used = {node_key(n) for c in rest if not c.tokens[0].startswith(".") for n in c.tokens[1:3]}
    named = bool(_ELEMENT_NAME.match(card.tokens[0]))
    looks = len(card.tokens) >= 3 and (
        all(is_ground(n) or node_key(n) in used for n in card.tokens[1:3])
        or (len(card.tokens) >= 4 and _has_value(card, letter, models))
    )
    try:
        _element(card, models)
    except ProblemError as error:
        if named:  # R1, Vin2: a card, broken
            raise
        if not looks:
            return True
        raise ProblemError(
            f"{error} (the first line reads as this element card; if it is the title, pass "
            "title=True)"
        ) from None
    return False


def parse_netlist(text: str, title: bool | None = None) -> Circuit:
    """Parse a netlist into a :class:`~binlin.circuits.Circuit`.

    Parameters
    ----------
    text : str
        The netlist (see the module docstring for the format).
    title : bool, optional
        Whether the first line is a title, as in SPICE. ``True``: always
        (SPICE's rule); ``False``: never; ``None`` (default): decided from
        the first non-blank line, so netlists with and without a title line
        both work. It is not a title if it is a comment or a dot card, nor if
        it is an element card: its first token names an element of a known
        letter (``R1``, and also ``Vcc`` or ``Rload``: SPICE needs no digit)
        and the card, continuation lines included, reads as one. A card that
        does not read but looks like one (a name with a number, ``R1 a 1k``;
        two nodes that are ground or used below, ``Vin in 0``; or the
        element's kind of value after them, ``Vcc vcc 0 DC 12 AC 1``) raises
        its error instead of becoming the title. Anything else is the title
        (``Diode clamp``, ``+12V rail``, a line of punctuation). A
        ``.title`` card anywhere replaces the title. A leading byte-order
        mark is dropped whatever the rule.

    Raises
    ------
    ParameterError
        If ``title`` is not ``True``, ``False`` or ``None`` (numpy's bools
        are taken too).
    ProblemError
        With the line number, for unknown element letters, missing nodes or
        values, unreadable numbers, unknown models or model parameters,
        duplicate names, and (when the circuit is formulated) loops of voltage
        sources and nodes with no DC path to ground.
    """
    from .circuit import Circuit

    if not isinstance(text, str):
        raise ProblemError(f"text: expected the netlist as a str, got {type(text).__name__}")
    title = check_flag(title, "title", "decide from the first line")
    # an editor's byte-order mark is not part of the first card's name
    lines = text.removeprefix("\ufeff").splitlines()
    circuit_title = ""
    first = next((i for i, s in enumerate(lines) if s.strip()), None)
    if first is not None and (title or (title is None and _first_line_is_title(lines, first))):
        circuit_title = lines[first].strip()
        lines[first] = ""  # keep the numbering of the other lines
    kept = _cards("\n".join(lines))
    models = _collect_models(kept)
    circuit = Circuit(title=circuit_title)
    for card in kept:
        key = fold(card.tokens[0])
        if key.startswith("."):
            if key == ".title":
                circuit.title = card.text[len(".title") :].strip()
            elif key == ".model" or key in _IGNORED_CARDS:
                pass
            elif key == ".endc":
                raise ProblemError(f"line {card.line}: .endc without .control")
            elif key in _UNSUPPORTED_CARDS:
                raise ProblemError(
                    f"line {card.line}: {key} ({_UNSUPPORTED_CARDS[key]}) is not supported; binlin "
                    "computes DC operating points and DC sweeps"
                )
            else:
                raise ProblemError(f"line {card.line}: unknown control card {card.tokens[0]!r}")
            continue
        circuit.add(_element(card, models))
    return circuit


def _collect_models(cards: list[_Card]) -> dict[str, DiodeModel]:
    models: dict[str, DiodeModel] = {}
    for card in cards:
        if fold(card.tokens[0]) != ".model":
            continue
        model = _parse_model(card)
        key = fold(model.name)
        if key in models:
            raise ProblemError(
                f"line {card.line} ({model.name}): duplicate model name; already declared on line "
                f"{models[key].line}"
            )
        models[key] = model
    return models
