"""What a reader dropped or doubted, and the error it raises on malformed input.

Every reader returns a ReadReport next to its records: a reader never drops more than its report
counts. `DatasetError` names the file and the row or element of the first malformed item.
"""
from __future__ import annotations

import warnings
from collections import Counter
from dataclasses import dataclass, field
from typing import Dict, List, Optional


class DatasetError(ValueError):
    """A malformed input file; the message names the file and the row or element."""

    def __init__(self, path, where: Optional[str], message: str):
        self.path = str(path)
        self.where = where
        loc = f"{self.path}: {where}" if where else self.path
        super().__init__(f"{loc}: {message}")


@dataclass
class ReadReport:
    """Counts of dropped items by reason, plus notes on data kept but doubted."""
    dropped: Counter = field(default_factory=Counter)
    flagged: Counter = field(default_factory=Counter)   # kept, but changed or doubted
    notes: List[str] = field(default_factory=list)
    examples: Dict[str, List[str]] = field(default_factory=dict)  # reason -> first few items
    max_examples: int = 5

    def drop(self, reason: str, n: int = 1, item: Optional[str] = None) -> None:
        self.dropped[reason] += n
        if item is not None:
            ex = self.examples.setdefault(reason, [])
            if len(ex) < self.max_examples:
                ex.append(item)

    def flag(self, reason: str, n: int = 1, item: Optional[str] = None) -> None:
        self.flagged[reason] += n
        if item is not None:
            ex = self.examples.setdefault(reason, [])
            if len(ex) < self.max_examples:
                ex.append(item)

    def note(self, message: str) -> None:
        self.notes.append(message)

    def merge(self, other: "ReadReport", prefix: str = "") -> "ReadReport":
        for reason, n in list(other.dropped.items()) + list(other.flagged.items()):
            key = f"{prefix}{reason}"
            target = self.dropped if reason in other.dropped else self.flagged
            target[key] += n
            for item in other.examples.get(reason, []):
                ex = self.examples.setdefault(key, [])
                if len(ex) < self.max_examples:
                    ex.append(item)
        self.notes.extend(f"{prefix}{n}" for n in other.notes)
        return self

    @property
    def total_dropped(self) -> int:
        return sum(self.dropped.values())

    def summary(self) -> str:
        lines = []
        for reason, n in sorted(self.dropped.items()):
            ex = self.examples.get(reason)
            lines.append(f"dropped {n}: {reason}" + (f" (e.g. {', '.join(ex)})" if ex else ""))
        for reason, n in sorted(self.flagged.items()):
            ex = self.examples.get(reason)
            lines.append(f"flagged {n}: {reason}" + (f" (e.g. {', '.join(ex)})" if ex else ""))
        lines.extend(self.notes)
        return "\n".join(lines)

    def warn(self, source: str) -> None:
        """Emits one Python warning summarising the report, when there is anything to say."""
        if self.dropped or self.flagged or self.notes:
            warnings.warn(f"{source}:\n{self.summary()}", stacklevel=2)


def parse_id(value) -> int:
    """An id or reference as the core holds it (int64). TypeError or ValueError otherwise, so
    that a reader names the item instead of the bindings failing on an id of 2**63."""
    v = int(value)
    if not -2 ** 63 <= v < 2 ** 63:
        raise ValueError(f"{v} is outside the 64-bit range of ids")
    return v


def parse_xml_root(path, root_tag: str):
    """The root element of an XML file, which must be <root_tag>; DatasetError (file, line) otherwise."""
    import xml.etree.ElementTree as ET
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        line = e.position[0] if getattr(e, "position", None) else "?"
        raise DatasetError(path, f"line {line}", f"not valid XML: {e}") from None
    except OSError as e:
        raise DatasetError(path, None, str(e)) from None
    if root.tag != root_tag:
        raise DatasetError(path, f"root element <{root.tag}>", f"expected <{root_tag}>")
    return root
