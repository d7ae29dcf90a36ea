"""The FMU's variables as a Markdown table, generated from its modelDescription.xml.

    python -m wlbfmu.fmu.variables FMU [--readme README.md]

prints the table, or with ``--readme`` rewrites the block between the README's
``<!-- fmu-variables:begin -->`` and ``<!-- fmu-variables:end -->`` markers (a test checks that the
block equals what the FMU says, so the README is never typed by hand).
"""

from __future__ import annotations

import argparse
import re
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

__all__ = ["BEGIN", "END", "readme_block", "variables_markdown"]

BEGIN = "<!-- fmu-variables:begin -->"
END = "<!-- fmu-variables:end -->"
_ORDER = {"input": 0, "parameter": 1, "output": 2}


def variables_markdown(fmu: str | Path) -> str:
    """Markdown table: name, causality, variability, type, unit, valid range, description (no
    start values: those depend on the configuration the FMU was built for)."""
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    rows = []
    for sv in root.iter("ScalarVariable"):
        kind = next(iter(sv))
        lo, hi = kind.get("min"), kind.get("max")
        valid = f"{_number(lo)} … {_number(hi)}" if lo is not None and hi is not None else "-"
        rows.append((_ORDER.get(sv.get("causality"), 3), sv.get("name"), sv.get("causality", ""),
                     sv.get("variability", "continuous"), kind.tag, kind.get("unit", "-"), valid,
                     (sv.get("description") or "").replace("|", "/")))
    rows.sort(key=lambda r: r[0])  # stable: registration order within a causality
    lines = ["| variable | causality | variability | type | unit | range | description |",
             "|---|---|---|---|---|---|---|"]
    lines += [f"| `{r[1]}` | {r[2]} | {r[3]} | {r[4]} | {r[5]} | {r[6]} | {r[7]} |" for r in rows]
    return "\n".join(lines)


def _number(text: str) -> str:
    """A model description's number, short (``1e+08`` for 100000000.0)."""
    return f"{float(text):g}"


def readme_block(text: str) -> str | None:
    """The table currently between the markers (None when the markers are missing)."""
    m = re.search(re.escape(BEGIN) + r"\n(.*?)" + re.escape(END), text, flags=re.S)
    return m.group(1).strip() if m else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmu", type=Path)
    ap.add_argument("--readme", type=Path, help="rewrite the marked block of this README")
    args = ap.parse_args(argv)
    table = variables_markdown(args.fmu)
    if args.readme is None:
        print(table)
        return 0
    text = args.readme.read_text()
    if readme_block(text) is None:
        raise SystemExit(f"{args.readme} has no {BEGIN} ... {END} block")
    new = re.sub(re.escape(BEGIN) + r"\n.*?" + re.escape(END), lambda _: f"{BEGIN}\n{table}\n{END}", text,
                 flags=re.S)
    args.readme.write_text(new)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
