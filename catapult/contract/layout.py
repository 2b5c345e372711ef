"""Named vector layouts: one declaration gives names, offsets, units and plot labels of a flat vector.

A :class:`Layout` is an ordered list of items, each an :class:`Entry` (one number, or ``size`` numbers of
one quantity) or a :class:`Block` (a nested layout, optionally repeated ``count`` times). From the
declaration it answers, by name, where a quantity sits (:meth:`Layout.index`, :meth:`Layout.slice`,
:meth:`Layout.indices` for nested and repeated items), splits or assembles a vector
(:meth:`Layout.unpack`, :meth:`Layout.pack`) and makes a symbolic vector (:meth:`Layout.casadi_sym`,
:meth:`Layout.sympy_symbols`), in the manner of CasADi's ``casadi.tools.struct_symSX`` and of acados'
``x_labels``: nothing downstream indexes a vector by number.

Standard library only; ``sympy`` is imported inside :meth:`Layout.sympy_symbols` when it is called, and a
CasADi symbol class is passed in by the caller, so importing this module needs neither.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["Block", "Entry", "Layout", "unit_tag"]


def unit_tag(unit: str) -> str:
    """The unit as a name suffix: ``"m/s" -> "mps"``, ``"rad/s" -> "radps"``, ``"m/s^2" -> "mps2"``.

    Parameters
    ----------
    unit : str
        A unit as written in the layouts (``"-"`` for a pure number).

    Returns
    -------
    str
        Letters and digits only; empty for ``"-"``.
    """
    if unit in ("", "-"):
        return ""
    return unit.replace("/", "p").replace("^", "").replace(" ", "").replace("*", "")


@dataclass(frozen=True)
class Entry:
    """One named quantity of a layout: ``size`` numbers (1 for a scalar).

    Attributes
    ----------
    name : str
        Its name (unique within the layout; it may contain dots, as ``"cart.mass_kg"`` does).
    unit : str
        SI unit, ``"-"`` for a pure number.
    label : str
        Plot label, with the unit in brackets (``"$x_f$ [m]"``); the name and unit by default.
    doc : str
        One line saying what it is.
    size : int
        How many numbers (1 for a scalar).
    """

    name: str
    unit: str = "-"
    label: str = ""
    doc: str = ""
    size: int = 1

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"entry name = {self.name!r}: expected a non-empty string")
        if not isinstance(self.size, int) or self.size < 0:
            raise ValueError(f"entry {self.name!r}: size = {self.size!r}: expected an integer >= 0")
        if not self.label:
            object.__setattr__(self, "label", f"{self.name} [{self.unit}]")

    @property
    def column(self) -> str:
        """Name with its unit as suffix (``"x_f_m"``, ``"U_mps"``): a CSV column header."""
        tag = unit_tag(self.unit)
        return f"{self.name}_{tag}" if tag else self.name


@dataclass(frozen=True)
class Block:
    """A nested layout within a layout, once (``count`` None) or repeated ``count`` times.

    Attributes
    ----------
    name : str
        Its name (unique within the enclosing layout).
    layout : Layout
        What one copy holds.
    count : int or None
        Number of consecutive copies; None for a single copy without a repeat dimension.
    """

    name: str
    layout: Layout
    count: int | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or "." in self.name:
            raise ValueError(f"block name = {self.name!r}: expected a non-empty string without '.'")
        if self.count is not None and (not isinstance(self.count, int) or self.count < 0):
            raise ValueError(f"block {self.name!r}: count = {self.count!r}: expected an integer >= 0 or None")

    @property
    def size(self) -> int:
        """Numbers held by the block."""
        return self.layout.size * (1 if self.count is None else self.count)


Item = Entry | Block


def _shift(tree: Any, offset: int) -> Any:
    """``tree`` (an int or nested lists of ints) with ``offset`` added to every int."""
    if isinstance(tree, int):
        return tree + offset
    return [_shift(t, offset) for t in tree]


class Layout:
    """An ordered, named layout of a flat vector.

    Parameters
    ----------
    name : str
        Name of the vector (``"x"``, ``"p"``, ``"w"``); the name of its symbolic vector.
    items : iterable of Entry or Block
        The quantities, in vector order.

    Examples
    --------
    >>> xy = Layout("s", [Entry("x", "m"), Entry("v", "m/s")])
    >>> xy.index("v"), xy.size, xy.names
    (1, 2, ('x', 'v'))
    >>> xy.unpack([3.0, 4.0])
    {'x': 3.0, 'v': 4.0}
    """

    def __init__(self, name: str, items: Iterable[Item]) -> None:
        self.name = name
        self.items: tuple[Item, ...] = tuple(items)
        self._offset: dict[str, int] = {}
        self._item: dict[str, Item] = {}
        offset = 0
        for item in self.items:
            if not isinstance(item, Entry | Block):
                raise TypeError(f"layout {name!r}: item {item!r}: expected an Entry or a Block")
            if item.name in self._item:
                raise ValueError(f"layout {name!r}: the name {item.name!r} appears twice")
            self._offset[item.name] = offset
            self._item[item.name] = item
            offset += item.size
        self.size = offset

    # -- look-up -------------------------------------------------------------------------------------------

    def __len__(self) -> int:
        return self.size

    def __iter__(self) -> Iterator[Item]:
        return iter(self.items)

    def __contains__(self, name: object) -> bool:
        return name in self._item

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Layout) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash((self.name, self.names, self.size))

    def __repr__(self) -> str:
        return f"Layout({self.name!r}, {list(self.names)!r}, size={self.size})"

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the items, in order."""
        return tuple(item.name for item in self.items)

    def item(self, name: str) -> Item:
        """The item called ``name``.

        Parameters
        ----------
        name : str
            Name of an item of this layout.

        Raises
        ------
        KeyError
            Naming the layout, the unknown name and the closest names.
        """
        try:
            return self._item[name]
        except KeyError:
            close = difflib.get_close_matches(str(name), self.names, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else f"; expected one of {', '.join(self.names)}"
            raise KeyError(f"{name!r} is not in the layout {self.name!r}{hint}") from None

    def offset(self, name: str) -> int:
        """Position of the first number of item ``name``.

        Parameters
        ----------
        name : str
            Name of an item of this layout.
        """
        self.item(name)
        return self._offset[name]

    def slice(self, name: str) -> slice:
        """The numbers of item ``name`` as a slice of the vector (a dotted path reaches into single blocks).

        Parameters
        ----------
        name : str
            Name of an item of this layout, or a dotted path through blocks that are not repeated.

        Raises
        ------
        TypeError
            The path runs through a repeated block (its numbers are not contiguous; use :meth:`indices`).
        """
        head, rest = self._split(name)
        item = self.item(head)
        start = self._offset[head]
        if not rest:
            return slice(start, start + item.size)
        if isinstance(item, Block) and item.count is None:
            inner = item.layout.slice(rest)
            return slice(start + inner.start, start + inner.stop)
        raise TypeError(f"layout {self.name!r}: {name!r} runs through the repeated block {head!r}; use indices()")

    def shape(self, path: str) -> tuple[int, ...]:
        """Shape of :meth:`indices` of ``path``: one dimension per repeated block, then the size of the end.

        A scalar entry ends in ``()``, an entry of size n in ``(n,)``, a block in ``(size,)`` (repeated:
        ``(count, size)``).

        Parameters
        ----------
        path : str
            Dotted path from this layout.
        """
        head, rest = self._split(path)
        item = self.item(head)
        if isinstance(item, Entry):
            return () if item.size == 1 else (item.size,)
        lead = () if item.count is None else (item.count,)
        return lead + (item.layout.shape(rest) if rest else (item.layout.size,))

    def span(self, first: str, last: str) -> slice:
        """The slice from item ``first`` to item ``last``, both included.

        Parameters
        ----------
        first, last : str
            Names of items of this layout, ``first`` not after ``last``.
        """
        start, stop = self.offset(first), self.slice(last).stop
        if stop <= start:
            raise ValueError(f"layout {self.name!r}: {last!r} comes before {first!r}")
        return slice(start, stop)

    def entries_of(self, first: str, last: str) -> tuple[Item, ...]:
        """The items from ``first`` to ``last``, both included (see :meth:`span`).

        Parameters
        ----------
        first, last : str
            Names of items of this layout, ``first`` not after ``last``.
        """
        self.span(first, last)
        return self.items[self.names.index(first): self.names.index(last) + 1]

    def index(self, name: str) -> int:
        """Position of the scalar entry ``name`` (a dotted path reaches into single blocks).

        Parameters
        ----------
        name : str
            ``"theta"``, or ``"x.theta"`` for an entry of the block ``x``.

        Raises
        ------
        KeyError
            Unknown name.
        TypeError
            ``name`` is not a scalar (use :meth:`slice` or :meth:`indices`).
        """
        found = self.indices(name)
        if not isinstance(found, int):
            raise TypeError(f"layout {self.name!r}: {name!r} holds {self._size_of(name)} numbers, not one; "
                            "use slice() or indices()")
        return found

    def _split(self, path: str) -> tuple[str, str]:
        """``(item name, rest of the path)``: the whole path when it names an item, else split at a block."""
        head, _, rest = path.partition(".")
        if path in self._item or not isinstance(self._item.get(head), Block):
            return path, ""
        return head, rest

    def _size_of(self, path: str) -> int:
        head, rest = self._split(path)
        item = self.item(head)
        if rest and isinstance(item, Block):
            return item.layout._size_of(rest)
        return item.size

    def indices(self, path: str | None = None) -> Any:
        """Positions of ``path`` in the vector: an int, or nested lists of ints.

        A scalar entry gives an int, an entry of size n a list of n ints, a block its layout's
        :meth:`indices`, and a block repeated ``count`` times a list of ``count`` of those. A dotted path
        picks inside blocks: ``"stage.X.x"`` of a repeated block ``stage`` gives ``count`` lists of the
        positions of ``x`` (``numpy.asarray`` turns it into an index array).

        Parameters
        ----------
        path : str, optional
            Dotted path from this layout; None gives ``0 .. size - 1``.
        """
        if path is None:
            return list(range(self.size))
        head, rest = self._split(path)
        item = self.item(head)
        start = self._offset[head]
        if isinstance(item, Entry):
            return start if item.size == 1 else list(range(start, start + item.size))
        inner = item.layout.indices(rest or None)
        if item.count is None:
            return _shift(inner, start)
        return [_shift(inner, start + k * item.layout.size) for k in range(item.count)]

    # -- flat views ----------------------------------------------------------------------------------------

    def entries(self) -> list[tuple[str, Entry]]:
        """Every entry in vector order with its dotted name (``"x.theta"``; ``"H[2].x_f"`` when repeated)."""
        out: list[tuple[str, Entry]] = []
        for item in self.items:
            if isinstance(item, Entry):
                out.append((item.name, item))
                continue
            copies = [""] if item.count is None else [f"[{k}]" for k in range(item.count)]
            for tag in copies:
                out.extend((f"{item.name}{tag}.{n}", e) for n, e in item.layout.entries())
        return out

    @property
    def flat_names(self) -> tuple[str, ...]:
        """One name per number (``"name[i]"`` for the numbers of a sized entry)."""
        out: list[str] = []
        for name, entry in self.entries():
            out.extend([name] if entry.size == 1 else [f"{name}[{i}]" for i in range(entry.size)])
        return tuple(out)

    def _per_number(self, attribute: str) -> tuple[str, ...]:
        out: list[str] = []
        for _, entry in self.entries():
            out.extend([getattr(entry, attribute)] * entry.size)
        return tuple(out)

    @property
    def units(self) -> tuple[str, ...]:
        """Unit of every number."""
        return self._per_number("unit")

    @property
    def labels(self) -> tuple[str, ...]:
        """Plot label of every number."""
        return self._per_number("label")

    @property
    def columns(self) -> tuple[str, ...]:
        """Name and unit of every scalar entry (``"x_f_m"``): CSV column headers."""
        return tuple(entry.column for _, entry in self.entries())

    # -- values --------------------------------------------------------------------------------------------

    def unpack(self, vector: Any) -> dict[str, Any]:
        """Split ``vector`` into ``{name: part}``: a scalar entry gives ``vector[i]``, others ``vector[slice]``.

        Works on anything that can be indexed by int and slice: lists, NumPy arrays, CasADi SX/MX/DM.

        Parameters
        ----------
        vector : sequence
            ``size`` numbers or symbols.
        """
        n = len(vector) if not hasattr(vector, "numel") else int(vector.numel())
        if n != self.size:
            raise ValueError(f"layout {self.name!r}: got a vector of {n} entries, expected {self.size}")
        return {item.name: vector[self._offset[item.name]] if isinstance(item, Entry) and item.size == 1
                else vector[self.slice(item.name)] for item in self.items}

    def pack(self, values: Mapping[str, Any]) -> list[float]:
        """The flat vector (a list of floats) of ``{name: value}``, every item named exactly once.

        Parameters
        ----------
        values : mapping
            A number for each scalar entry, a sequence of ``size`` numbers for the others.

        Raises
        ------
        KeyError
            An item is missing or a name is unknown.
        ValueError
            A value has the wrong length.
        """
        unknown = sorted(set(values) - set(self.names))
        if unknown:
            raise KeyError(f"{unknown[0]!r} is not in the layout {self.name!r}; expected {', '.join(self.names)}")
        out: list[float] = []
        for item in self.items:
            if item.name not in values:
                raise KeyError(f"layout {self.name!r}: no value for {item.name!r}")
            value = values[item.name]
            if isinstance(item, Entry) and item.size == 1 and not isinstance(value, Sequence):
                out.append(float(value))
                continue
            flat = _flatten(value)
            if len(flat) != item.size:
                raise ValueError(f"layout {self.name!r}: {item.name!r} has {len(flat)} numbers, expected {item.size}")
            out.extend(float(v) for v in flat)
        return out

    def casadi_sym(self, kind: Any) -> Any:
        """A symbolic column vector ``kind.sym(name, size)`` (``kind`` is ``casadi.SX`` or ``casadi.MX``).

        Parameters
        ----------
        kind : type
            The CasADi symbol class (passed in, so this module does not import CasADi).
        """
        return kind.sym(self.name, self.size)

    def sympy_symbols(self, **assumptions: Any) -> list[Any]:
        """One real SymPy symbol per number, named by :attr:`flat_names` (imports SymPy when called).

        Parameters
        ----------
        **assumptions
            SymPy assumptions (``real=True`` unless given).
        """
        import sympy

        assumptions.setdefault("real", True)
        return [sympy.Symbol(name, **assumptions) for name in self.flat_names]

    # -- records -------------------------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready record of the layout (what ``MANIFEST.json`` holds), read back by :meth:`from_dict`."""
        items: list[dict[str, Any]] = []
        for item in self.items:
            if isinstance(item, Entry):
                items.append({"name": item.name, "unit": item.unit, "label": item.label, "doc": item.doc,
                              "size": item.size})
            else:
                items.append({"name": item.name, "count": item.count, "layout": item.layout.to_dict()})
        return {"name": self.name, "size": self.size, "items": items}

    @classmethod
    def from_dict(cls, record: Mapping[str, Any]) -> Layout:
        """The layout of a :meth:`to_dict` record.

        Parameters
        ----------
        record : mapping
            As written by :meth:`to_dict`.
        """
        items: list[Item] = []
        for item in record["items"]:
            if "layout" in item:
                items.append(Block(item["name"], cls.from_dict(item["layout"]), item["count"]))
            else:
                items.append(Entry(item["name"], item["unit"], item["label"], item["doc"], item["size"]))
        layout = cls(record["name"], items)
        if layout.size != record["size"]:
            raise ValueError(f"layout {record['name']!r}: the items hold {layout.size} numbers, the record says "
                             f"{record['size']}")
        return layout


def _flatten(tree: Any) -> list[Any]:
    """Nested sequences (lists, tuples, arrays) as one flat list."""
    if isinstance(tree, int | float) or not hasattr(tree, "__iter__"):
        return [tree]
    out: list[Any] = []
    for t in tree:
        out.extend(_flatten(t))
    return out
