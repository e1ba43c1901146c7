"""Reproducible output: the date a written file carries instead of the wall clock.

No file jawgen writes holds the time it was written: identical inputs give byte-identical folders
(shared/DESIGN.md, "Contract details"). A file format that wants a date gets source_date(): the
SOURCE_DATE_EPOCH of https://reproducible-builds.org/specs/source-date-epoch/ when the environment sets it,
else a fixed epoch.
The command line checks the variable before any command runs (a malformed value is bad input, exit 2).
"""

from __future__ import annotations

import os
from datetime import datetime, timezone

from .errors import PartError

__all__ = ["FIXED_EPOCH", "source_date"]

#: the date a file carries when SOURCE_DATE_EPOCH is not set: 2000-01-01 00:00 UTC, in seconds since
#: 1970-01-01 UTC (the date ezdxf writes with its fixed-metadata option)
FIXED_EPOCH = 946684800


def source_date(environ=None) -> datetime:
    """The date (UTC, timezone-aware) a written file carries: the environment's SOURCE_DATE_EPOCH (whole
    seconds since 1970-01-01 UTC) when set and not empty, else FIXED_EPOCH. environ: the mapping to read
    (default os.environ).

    A malformed SOURCE_DATE_EPOCH (not a whole non-negative number, or past the year 9999) raises PartError
    naming it."""
    raw = (os.environ if environ is None else environ).get("SOURCE_DATE_EPOCH", "").strip()
    if not raw:
        return datetime.fromtimestamp(FIXED_EPOCH, tz=timezone.utc)
    if not (raw.isascii() and raw.isdigit()):
        raise PartError("SOURCE_DATE_EPOCH", f"must be a whole number of seconds since 1970-01-01 UTC, "
                                             f"got {raw!r}: fix it or unset it")
    try:
        return datetime.fromtimestamp(int(raw), tz=timezone.utc)
    except (OverflowError, OSError, ValueError):  # past datetime's range (the year 9999)
        raise PartError("SOURCE_DATE_EPOCH", f"{raw} s is past the dates a file can carry (the year 9999): "
                                             f"fix it or unset it") from None
