"""Small tables that print as aligned text and render as markdown in notebooks.

:class:`Table` is what :meth:`usvcore.Identification.table` returns: a sequence of row tuples
(so ``for quantity, unit, identified, exact, paper in ident.table()`` works), with named
columns, ``str()`` for a terminal, ``_repr_markdown_`` for Jupyter, :meth:`Table.to_markdown`
for reports and :meth:`Table.to_dataframe` (pandas, optional).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, overload

if TYPE_CHECKING:
    import pandas as pd

#: How a missing value (None) is shown.
MISSING = "n/a"


def _cell(value: Any, digits: int) -> str:
    if value is None:
        return MISSING
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _markdown_cell(text: str) -> str:
    return text.replace("|", "\\|")


@dataclass(frozen=True)
class Table(Sequence[tuple[Any, ...]]):
    """Rows of values under named columns.

    Parameters
    ----------
    columns : tuple of str
        Column names.
    rows : tuple of tuple
        One tuple per row, as long as ``columns``; None is a missing value (shown as ``n/a``).
    title : str
        Shown above the text form (not in the markdown form's table).
    digits : int
        Significant digits of floats in the text and markdown forms (the rows keep full
        precision).

    Raises
    ------
    ValueError
        A row whose length is not the number of columns.
    """

    columns: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    title: str = ""
    digits: int = 6

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", tuple(self.columns))
        object.__setattr__(self, "rows", tuple(tuple(r) for r in self.rows))
        for i, row in enumerate(self.rows):
            if len(row) != len(self.columns):
                raise ValueError(
                    f"Table: row {i} has {len(row)} values for {len(self.columns)} columns"
                )

    def __len__(self) -> int:
        return len(self.rows)

    @overload
    def __getitem__(self, index: int) -> tuple[Any, ...]: ...

    @overload
    def __getitem__(self, index: slice) -> Sequence[tuple[Any, ...]]: ...

    def __getitem__(self, index: int | slice) -> tuple[Any, ...] | Sequence[tuple[Any, ...]]:
        return self.rows[index]

    def __iter__(self) -> Iterator[tuple[Any, ...]]:
        return iter(self.rows)

    def column(self, name: str) -> list[Any]:
        """The values of one column, top to bottom.

        Parameters
        ----------
        name : str
            One of :attr:`columns`.

        Returns
        -------
        list

        Raises
        ------
        KeyError
            No column of that name.
        """
        if name not in self.columns:
            raise KeyError(f"Table: no column {name!r}; columns are {', '.join(self.columns)}")
        j = self.columns.index(name)
        return [row[j] for row in self.rows]

    def _cells(self) -> list[list[str]]:
        return [[_cell(v, self.digits) for v in row] for row in self.rows]

    def __str__(self) -> str:
        cells = self._cells()
        widths = [max([len(c)] + [len(r[j]) for r in cells]) for j, c in enumerate(self.columns)]

        def line(values: Sequence[str]) -> str:
            return "  ".join(v.ljust(w) for v, w in zip(values, widths, strict=True)).rstrip()

        out = [self.title] if self.title else []
        out += [line(self.columns), line(["-" * w for w in widths])]
        out += [line(r) for r in cells]
        return "\n".join(out)

    def to_markdown(self) -> str:
        """The table in markdown (a pipe table; floats to :attr:`digits` digits).

        Returns
        -------
        str
        """
        head = "| " + " | ".join(_markdown_cell(c) for c in self.columns) + " |"
        rule = "|" + "---|" * len(self.columns)
        body = ["| " + " | ".join(_markdown_cell(c) for c in r) + " |" for r in self._cells()]
        return "\n".join([head, rule, *body])

    def _repr_markdown_(self) -> str:
        title = f"**{self.title}**\n\n" if self.title else ""
        return title + self.to_markdown()

    def to_dataframe(self) -> pd.DataFrame:
        """The rows as a :class:`pandas.DataFrame` under :attr:`columns` (full precision).

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            pandas is not installed (``pip install pandas``).
        """
        from .frames import require_pandas

        pandas = require_pandas("Table.to_dataframe")
        return pandas.DataFrame(list(self.rows), columns=list(self.columns))


__all__ = ["MISSING", "Table"]
