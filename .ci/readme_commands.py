"""Print one of the README's two quickstart commands: ``demo`` (the first) or ``test`` (the second).

CI runs exactly what the README says: ``.ci/run`` evaluates the output of
``python3 .ci/readme_commands.py test`` as written, outside any activated virtual environment.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def quickstart(text: str) -> list[str]:
    """The bash code blocks of the README's ``## Quickstart`` section, in order."""
    m = re.search(r"^## Quickstart\n(.*?)(?=^## )", text, flags=re.S | re.M)
    if m is None:
        raise SystemExit("README.md has no '## Quickstart' section")
    return [b.strip() for b in re.findall(r"```bash\n(.*?)```", m.group(1), flags=re.S)]


def main() -> int:
    which = sys.argv[1] if len(sys.argv) > 1 else ""
    blocks = quickstart(README.read_text())
    if len(blocks) != 2:
        raise SystemExit(f"README quickstart has {len(blocks)} commands, expected exactly 2")
    if which not in ("demo", "test"):
        raise SystemExit("usage: readme_commands.py demo|test")
    print(blocks[0] if which == "demo" else blocks[1])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
