"""Write the course's GitHub address into its "open in Colab" and Binder links and Colab cells.

    python course.py address https://github.com/OWNER/NAME     (or OWNER/NAME)

The README's Colab and Binder links and the first code cell of every notebook (which clones the
course when the notebook runs in Google Colab) name the repository the course is published from.
Until that is known they hold the placeholder ``OWNER/REPO``; an instructor who publishes the course
(or a fork of it) runs this once and commits the result. Only that placeholder is replaced, in the
README and the notebooks, and the command says which files it changed; run it again with another
address after ``git checkout`` of those files.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PLACEHOLDER = "OWNER/REPO"
_ADDRESS = re.compile(r"^(?:https?://github\.com/)?([A-Za-z0-9](?:[A-Za-z0-9-]{0,38}))/([A-Za-z0-9._-]{1,100}?)(?:\.git)?/?$")


class AddressError(ValueError):
    """The address is not a GitHub repository's."""


def parse(address: str) -> str:
    """``OWNER/NAME`` from ``https://github.com/OWNER/NAME(.git)`` or ``OWNER/NAME``."""
    m = _ADDRESS.match(str(address).strip())
    if not m or m.group(2) in (".", ".."):
        raise AddressError(f"{address!r} is not a GitHub repository's address; give it as "
                           "https://github.com/OWNER/NAME or OWNER/NAME")
    return f"{m.group(1)}/{m.group(2)}"


def files(root: Path = ROOT) -> list[Path]:
    """The files that carry the address: the README and the notebooks."""
    return [root / "README.md"] + sorted((root / "notebooks").glob("*.ipynb"))


def set_address(address: str, root: Path = ROOT) -> list[Path]:
    """Replace the placeholder by ``address`` in :func:`files`; return the files changed."""
    repo = parse(address)
    changed = []
    for path in files(root):
        if not path.is_file():
            continue
        text = path.read_text(encoding="utf-8")
        if PLACEHOLDER in text:
            path.write_text(text.replace(PLACEHOLDER, repo), encoding="utf-8")
            changed.append(path)
    return changed


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print(__doc__)
        return 2
    try:
        changed = set_address(argv[0])
    except AddressError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if not changed:
        print(f"no file holds the placeholder {PLACEHOLDER} any more: the address was set before "
              "(git checkout README.md notebooks/ to set another)")
        return 1
    repo = parse(argv[0])
    print(f"set https://github.com/{repo} in {len(changed)} files: "
          + ", ".join(str(p.relative_to(ROOT)) if ROOT in p.parents else str(p) for p in changed))
    return 0


if __name__ == "__main__":
    sys.exit(main())
