"""Compiled steps of Eqs. 1-2 over flat CSR arrays, so a relaxation never returns to Python.

All layer-1 maps are one vector ``x`` (maps concatenated), the provincial hub is ``h`` and the connector
hub ``c``. Connectivity is binary and given as CSR index arrays:

* ``up`` (hub neuron -> its map inputs), ``down`` (map neuron -> its hub neurons) = W_prop,hub and its
  transpose;
* ``cup`` (connector neuron -> its provincial inputs) and ``cdown`` its transpose.

Every loop runs over the neurons a stimulus can reach (the live sets), not over every neuron taught,
except plain sequential scans (zeroing, a maximum), whose cost per neuron is a few nanoseconds.

One explicit Euler step integrates every map at once from the previous activities (a Jacobi sweep).
"""

from __future__ import annotations

import numpy as np

from pmp_schema.jit import kernel


@kernel
def _clip01(v: float) -> float:
    return 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)


@kernel
def _top_down(map_live, down_ptr, down_idx, is_word, dyad, descending, h, td):
    """Top-down drive of every live map neuron: max over its hub neurons (the least of its dyads for words)."""
    for i in map_live:
        if is_word[i]:
            m, n = 1.0, 0
            for p in range(down_ptr[i], down_ptr[i + 1]):
                k = down_idx[p]
                if dyad[k]:
                    if h[k] < m:
                        m = h[k]
                    n += 1
            td[i] = m if n > 0 else 0.0
        else:
            m = 0.0
            for p in range(down_ptr[i], down_ptr[i + 1]):
                v = descending[down_idx[p]]
                if v > m:
                    m = v
            td[i] = m


@kernel
def _record(row, x, h, c, map_live, hub_live, conn_live, rec_x, rec_h, rec_c):
    """One history row of the stepped neurons (loops: no temporary arrays inside the relaxation)."""
    for n in range(map_live.shape[0]):
        rec_x[row, n] = x[map_live[n]]
    for n in range(hub_live.shape[0]):
        rec_h[row, n] = h[hub_live[n]]
    for n in range(conn_live.shape[0]):
        rec_c[row, n] = c[conn_live[n]]


@kernel
def relax_kernel(
    x, h, c, s, sensed, is_word, dyad, map_live, hub_live, conn_live,
    up_ptr, up_idx, deg_h, down_ptr, down_idx,
    cup_ptr, cup_idx, deg_c,
    b, a_map, a_hub, recognise, max_steps, min_steps, tol, record_every,
    rec_x, rec_h, rec_c,
):
    """Integrate Eqs. 1-2 in place from (x, h, c) until the activities settle or ``max_steps`` pass.

    Args:
        x: layer-1 activities, all maps concatenated (modified in place).
        h: provincial-hub activities (modified in place).
        c: connector-hub activities (modified in place).
        s: S_prop of every map neuron (0 where its map has no sensory stream).
        sensed: whether each map neuron's map has a sensory stream now.
        is_word: whether each map neuron belongs to the word map.
        dyad: whether each provincial neuron binds two or more inputs.
        map_live: the map neurons that can become active (see :func:`live_sets`); the others stay 0.
        hub_live: the provincial neurons that can become active.
        conn_live: the connector neurons that can reach ``recognise`` (stepped; see :func:`connector_rest`).
        up_ptr: CSR row pointers of W_prop,hub (hub neuron -> map inputs).
        up_idx: CSR column indices of W_prop,hub.
        deg_h: number of inputs of every provincial neuron.
        down_ptr: CSR row pointers of W_hub,prop (map neuron -> hub neurons).
        down_idx: CSR column indices of W_hub,prop.
        cup_ptr: CSR row pointers of the connector hub's inputs (connector -> provincial neurons).
        cup_idx: CSR column indices of the connector hub's inputs.
        deg_c: number of inputs of every connector neuron.
        b: bifurcation parameter.
        a_map: dt / tau of the maps.
        a_hub: dt / tau of the hubs.
        recognise: connector activity from which an object feeds back top-down.
        max_steps: most steps.
        min_steps: fewest steps.
        tol: the relaxation stops once no activity changes by more than this in one step.
        record_every: keep one history row every this many steps (rows of rec_* are filled in order).
        rec_x: history buffer of x[map_live], (max_steps // record_every + 2, len(map_live)).
        rec_h: history buffer of h[hub_live].
        rec_c: history buffer of c[conn_live].

    Returns:
        (steps taken, history rows written, final top-down drive of every map neuron).

    """
    nx, nh, nc = x.shape[0], h.shape[0], c.shape[0]
    ff = np.zeros(nh)
    td_ph = np.zeros(nh)
    descending = np.zeros(nh)
    td = np.zeros(nx)
    cd = np.zeros(nc)
    rows = 0
    steps = 0
    recorded = -1
    for step in range(max_steps + 1):
        if step % record_every == 0:
            _record(rows, x, h, c, map_live, hub_live, conn_live, rec_x, rec_h, rec_c)
            rows += 1
            recorded = step
        # Eq. 1, bottom-up: mean activity of each hub neuron's inputs.
        for k in hub_live:
            acc = 0.0
            for p in range(up_ptr[k], up_ptr[k + 1]):
                acc += x[up_idx[p]]
            ff[k] = acc / deg_h[k]
        for j in conn_live:
            acc = 0.0
            for p in range(cup_ptr[j], cup_ptr[j + 1]):
                acc += h[cup_idx[p]]
            cd[j] = acc / deg_c[j]
        # Eq. 1, top-down: the connector hub feeds back from recognised objects only, so it is pushed
        # from the few recognised connector neurons rather than gathered over every connection.
        for k in hub_live:
            td_ph[k] = 0.0
        if b > 0.0:
            for j in conn_live:
                v = c[j]
                if v >= recognise:
                    for p in range(cup_ptr[j], cup_ptr[j + 1]):
                        k = cup_idx[p]
                        if v > td_ph[k]:
                            td_ph[k] = v
        for k in hub_live:
            descending[k] = h[k] if dyad[k] else b * td_ph[k]
        _top_down(map_live, down_ptr, down_idx, is_word, dyad, descending, h, td)
        if step == max_steps:
            break
        change = 0.0
        for k in hub_live:
            gap = td_ph[k] - ff[k]
            new = _clip01(h[k] + a_hub * (-h[k] + ff[k] + b * (gap if gap > 0.0 else 0.0)))
            change = max(change, abs(new - h[k]))
            h[k] = new
        for j in conn_live:
            new = _clip01(c[j] + a_hub * (-c[j] + cd[j]))
            change = max(change, abs(new - c[j]))
            c[j] = new
        # Eq. 2: senses where the map senses, top-down weighted by b.
        for i in map_live:
            if sensed[i]:
                gap = td[i] - s[i]
                target = s[i] + b * (gap if gap > 0.0 else 0.0)
            else:
                target = b * td[i]
            new = _clip01(x[i] + a_map * (-x[i] + target))
            change = max(change, abs(new - x[i]))
            x[i] = new
        steps = step + 1
        if steps >= min_steps and change < tol:
            break
    if recorded != steps:
        _record(rows, x, h, c, map_live, hub_live, conn_live, rec_x, rec_h, rec_c)
        rows += 1
    return steps, rows, td


@kernel
def live_sets(s, eps, up_ptr, up_idx, down_ptr, down_idx, dyad, cup_ptr, cup_idx, pivot_ptr, pivot_idx, deg_c,
              recognise):
    """The neurons a relaxation must step; every other one stays exactly at rest (or nearly, see eps).

    A map neuron is live if its sensory drive exceeds ``eps`` or a live dyad binds it (top-down reaches
    it); a provincial neuron is live if one of its inputs is. A connector neuron is stepped if enough of
    its inputs are live for its mean to reach ``recognise`` (only those can feed back); the others are
    set to their fixed point afterwards by :func:`connector_rest`. Candidates are found from the live
    provincial neurons through ``pivot`` (see :func:`pivots`), so the cost grows with what the stimulus
    reaches, not with how many objects share a colour or a size.

    Returns:
        (map_live, hub_live, conn_live) sorted index arrays.

    """
    nx, nh = s.shape[0], up_ptr.shape[0] - 1
    map_on = np.zeros(nx, dtype=np.bool_)
    hub_on = np.zeros(nh, dtype=np.bool_)
    stack = np.empty(nx, dtype=np.int64)
    top = 0
    for i in range(nx):
        if s[i] > eps:
            map_on[i] = True
            stack[top] = i
            top += 1
    while top > 0:
        top -= 1
        i = stack[top]
        for p in range(down_ptr[i], down_ptr[i + 1]):
            k = down_idx[p]
            if hub_on[k]:
                continue
            hub_on[k] = True
            if dyad[k]:
                for q in range(up_ptr[k], up_ptr[k + 1]):
                    j = up_idx[q]
                    if not map_on[j]:
                        map_on[j] = True
                        stack[top] = j
                        top += 1
    hub_live = np.flatnonzero(hub_on)
    seen = np.zeros(deg_c.shape[0], dtype=np.bool_)
    conn = np.empty(pivot_idx.shape[0], dtype=np.int64)
    n_conn = 0
    for k in hub_live:
        for p in range(pivot_ptr[k], pivot_ptr[k + 1]):
            j = pivot_idx[p]
            if seen[j]:
                continue
            seen[j] = True
            n = 0
            for q in range(cup_ptr[j], cup_ptr[j + 1]):
                if hub_on[cup_idx[q]]:
                    n += 1
            if n >= recognise * deg_c[j] - 1e-9:
                conn[n_conn] = j
                n_conn += 1
    return np.flatnonzero(map_on), hub_live, np.sort(conn[:n_conn])


@kernel
def connector_rest(c, h, cdown_ptr, cdown_idx, deg_c, stepped):
    """Set every connector neuron that was not stepped to its fixed point, the mean of its inputs.

    The sums are pushed from the provincial neurons that are active (``cdown``) in ascending order,
    which is the order of each connector's inputs, so they equal the sums gathered input by input.
    """
    acc = np.zeros(c.shape[0])
    for k in range(h.shape[0]):
        v = h[k]
        if v != 0.0:
            for p in range(cdown_ptr[k], cdown_ptr[k + 1]):
                acc[cdown_idx[p]] += v
    for j in range(c.shape[0]):
        if deg_c[j] != 0 and not stepped[j]:
            c[j] = acc[j] / deg_c[j]


@kernel
def pivots(cup_ptr, cup_idx, deg_c, fanout, recognise):
    """Index of the connectors under a few of their inputs, enough to find every recognisable one.

    A connector of d inputs reaches ``recognise`` only if at least need = ceil(recognise d) of them are
    active, so at least one of any d - need + 1 of its inputs is. Registering it under its d - need + 1
    inputs that feed the fewest connectors (``fanout``) lets :func:`live_sets` find it from those alone.

    Returns:
        (ptr, idx): CSR from provincial neuron to the connectors registered under it.

    """
    nh, nc = fanout.shape[0], deg_c.shape[0]
    rows = np.empty(cup_idx.shape[0], dtype=np.int64)
    cols = np.empty(cup_idx.shape[0], dtype=np.int64)
    n = 0
    for j in range(nc):
        d = cup_ptr[j + 1] - cup_ptr[j]
        if d == 0:
            continue
        need = 1
        while need < d and need < recognise * deg_c[j] - 1e-9:
            need += 1
        inputs = cup_idx[cup_ptr[j]:cup_ptr[j + 1]]
        order = np.argsort(fanout[inputs] * (nh + 1) + inputs)
        for q in range(d - need + 1):
            rows[n] = inputs[order[q]]
            cols[n] = j
            n += 1
    ptr = np.zeros(nh + 1, dtype=np.int64)
    for q in range(n):
        ptr[rows[q] + 1] += 1
    for k in range(nh):
        ptr[k + 1] += ptr[k]
    idx = np.empty(n, dtype=np.int64)
    fill = ptr[:-1].copy()
    for q in range(n):
        idx[fill[rows[q]]] = cols[q]
        fill[rows[q]] += 1
    return ptr, idx
