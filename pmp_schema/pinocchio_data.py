"""One Pinocchio data per model and thread, so that kinematics computed from several threads never mix."""

from __future__ import annotations

import threading

import pinocchio as pin

_local = threading.local()


def thread_data(model: pin.Model) -> pin.Data:
    """One Pinocchio data per model and thread: concurrent relaxations never share one."""
    cache = getattr(_local, "data", None)
    if cache is None:
        cache = _local.data = {}
    entry = cache.get(id(model))
    if entry is None or entry[0] is not model:
        if len(cache) > 16:  # bodies re-created with tools: keep the cache small
            cache.clear()
        entry = cache[id(model)] = (model, model.createData())
    return entry[1]
