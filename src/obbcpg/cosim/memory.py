"""How much memory a run or a sweep may take, checked before it starts: what the machine has
available now (bytes), so that a record or a run list that cannot fit is one line, not a
MemoryError or a machine swapping."""

from __future__ import annotations

import os


def available() -> int:
    """Bytes of memory available to a new allocation: MemAvailable of /proc/meminfo (Linux),
    else the free physical pages (SC_AVPHYS_PAGES), else all physical pages (SC_PHYS_PAGES)."""
    try:
        with open("/proc/meminfo") as info:
            for line in info:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    for pages in ("SC_AVPHYS_PAGES", "SC_PHYS_PAGES"):
        try:
            return os.sysconf(pages) * os.sysconf("SC_PAGE_SIZE")
        except (OSError, ValueError):
            continue
    return 2**63 - 1  # no way to tell: no bound from the machine


def gib(n: float) -> str:
    """n bytes in GiB, as the refusals write it."""
    return f"{n / 2**30:.3g} GiB"


def check(need: int, what: str, hint: str) -> None:
    """ValueError of one line when `need` bytes (of `what`) exceed what the machine has available."""
    have = available()
    if need > have:
        raise ValueError(f"{what} need {gib(need)} ({need} bytes); the machine has {gib(have)} available ({hint})")
