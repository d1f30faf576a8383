"""Progress of long computations (many reaches): a bar when asked for, or on its own above a stated size."""

from __future__ import annotations

from collections.abc import Callable

from pmp_schema.errors import InvalidTypeError

Step = Callable[[int], None]
Progress = bool | Step | None


def progress_bar(progress: object, total: int, *, unit: str, desc: str,
                 auto_above: int) -> tuple[Step, Callable[[], None]]:
    """A function to call with each finished count, and one that closes the bar.

    Args:
        progress: True (a tqdm bar on stderr), False (nothing), a function called with each
            finished count, or None: a bar when ``total`` exceeds ``auto_above``, so that a computation
            of minutes or hours never starts without a word.
        total: the count the computation will finish.
        unit: the bar's unit ("pt", "reach").
        desc: the bar's label.
        auto_above: the size from which None shows a bar.

    Raises:
        InvalidTypeError: ``progress`` is none of these.

    """
    if callable(progress):
        return progress, lambda: None
    if progress is not None and not isinstance(progress, bool):
        raise InvalidTypeError(f"progress must be True, False, None or a function of a count, got {progress!r}")
    if not (progress or (progress is None and total > auto_above)):
        return lambda n: None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, unit=unit, desc=desc, smoothing=0.1)
    return bar.update, bar.close
