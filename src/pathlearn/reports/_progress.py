"""Progress lines of the long experiments, on stderr so that tables on stdout stay clean."""

import sys


def stage(prefix: str, i: int, n: int, text: str, progress: bool) -> None:
    """Print ``[prefix i/n] text`` when ``progress`` is set."""
    if progress:
        print(f"[{prefix}{i}/{n}] {text}", file=sys.stderr, flush=True)
