"""Connected components and binary morphology in numpy, numbered and shaped as scipy's.

The nodes that need them (AMCL's particle clusters, the merger's change detection) start
without scipy: importing ``scipy.ndimage`` costs a node about 14 MiB, more than the work these
few functions do on the small masks they get. Each result equals scipy's (the tests compare):
``label`` and ``find_objects`` as ``scipy.ndimage``'s, ``connected_components`` as
``scipy.sparse.csgraph``'s, ``dilate`` as ``binary_dilation`` (border value 0), ``fill_holes``
as ``binary_fill_holes``.
"""
import numpy as np

#: neighbour offsets (row, col) that come after a cell in raster order, per connectivity
_FORWARD = {4: ((0, 1), (1, 0)), 8: ((0, 1), (1, -1), (1, 0), (1, 1))}


def connected_components(n, src, dst):
    """(labels (n,), count) of the undirected graph on nodes 0..n-1 with edges src[i]-dst[i],
    components numbered by their smallest node, as scipy.sparse.csgraph numbers them.

    Each node takes the smallest label among its neighbours (one sorted ``minimum.reduceat``
    pass), then follows its label's label (pointer jumping), until nothing changes: a few numpy
    passes for a particle histogram or an evidence mask."""
    label = np.arange(n)
    if n == 0:
        return label, 0
    src, dst = np.asarray(src, dtype=np.int64), np.asarray(dst, dtype=np.int64)
    src, dst = np.concatenate([src, dst, label]), np.concatenate([dst, src, label])  # both ways, and itself
    order = np.argsort(src, kind="stable")
    src, dst = src[order], dst[order]
    starts = np.flatnonzero(np.r_[True, src[1:] != src[:-1]])  # every node has its own edge
    while True:
        smallest = np.minimum.reduceat(label[dst], starts)
        new = np.minimum(label, smallest)
        while True:
            jumped = new[new]
            if np.array_equal(jumped, new):
                break
            new = jumped
        if np.array_equal(new, label):
            break
        label = new
    roots, numbered = np.unique(label, return_inverse=True)
    return numbered, int(roots.size)


def label(mask, connectivity=8):
    """(labels (int32, mask's shape; 0 = background), count) of a 2-D bool mask's connected
    regions (``connectivity`` 8 or 4), numbered 1.. in raster order of their first cell, as
    ``scipy.ndimage.label`` numbers them (with ``np.ones((3, 3))`` for 8)."""
    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise ValueError(f"label: a 2-D mask is needed, got {mask.ndim}-D")
    if connectivity not in _FORWARD:
        raise ValueError(f"label: connectivity must be 4 or 8, got {connectivity!r}")
    h, w = mask.shape
    rows, cols = np.nonzero(mask)  # raster order: node i is the i-th cell of the mask
    index = np.full((h + 2, w + 2), -1, dtype=np.int64)  # padded: neighbours off the grid are -1
    index[rows + 1, cols + 1] = np.arange(rows.size)
    src, dst = [], []
    for dr, dc in _FORWARD[connectivity]:
        other = index[rows + 1 + dr, cols + 1 + dc]
        found = other >= 0
        src.append(np.flatnonzero(found))
        dst.append(other[found])
    nodes, count = connected_components(rows.size, np.concatenate(src), np.concatenate(dst))
    labels = np.zeros((h, w), dtype=np.int32)
    labels[rows, cols] = nodes + 1
    return labels, count


def find_objects(labels, count=None):
    """[(row slice, col slice) bounding each label 1..count], as ``scipy.ndimage.find_objects``
    (None for a label with no cell)."""
    labels = np.asarray(labels)
    count = int(labels.max(initial=0)) if count is None else int(count)
    out = [None] * count
    rows, cols = np.nonzero(labels)
    if not rows.size:
        return out
    ids = labels[rows, cols].astype(np.int64) - 1
    keep = ids < count
    rows, cols, ids = rows[keep], cols[keep], ids[keep]
    big = np.iinfo(np.int64).max
    r0, c0 = np.full(count, big), np.full(count, big)
    r1, c1 = np.full(count, -1), np.full(count, -1)
    np.minimum.at(r0, ids, rows)
    np.minimum.at(c0, ids, cols)
    np.maximum.at(r1, ids, rows)
    np.maximum.at(c1, ids, cols)
    for i in np.flatnonzero(r1 >= 0):
        out[i] = (slice(int(r0[i]), int(r1[i]) + 1), slice(int(c0[i]), int(c1[i]) + 1))
    return out


def _cross():
    return np.array([[False, True, False], [True, True, True], [False, True, False]])


def dilate(mask, structure=None, iterations=1, within=None):
    """``scipy.ndimage.binary_dilation(mask, structure, iterations, mask=within)``: cells off the
    grid count as empty; ``structure`` (odd-sized, centred; default the 4-neighbour cross).
    With ``within``, each iteration adds only cells of ``within``."""
    mask = np.asarray(mask, dtype=bool)
    structure = _cross() if structure is None else np.asarray(structure, dtype=bool)
    sh, sw = structure.shape
    if sh % 2 == 0 or sw % 2 == 0:
        raise ValueError(f"dilate: the structure must have odd sides, got {structure.shape}")
    ch, cw = sh // 2, sw // 2
    h, w = mask.shape
    offsets = [(dr - ch, dc - cw) for dr, dc in zip(*np.nonzero(structure))]
    out = mask.copy()
    for _ in range(max(1, int(iterations))):
        padded = np.zeros((h + 2 * ch, w + 2 * cw), dtype=bool)
        padded[ch:ch + h, cw:cw + w] = out
        grown = np.zeros_like(out)
        for dr, dc in offsets:  # out[x] |= out[x - offset], as scipy defines dilation
            grown |= padded[ch - dr:ch - dr + h, cw - dc:cw - dc + w]
        if within is not None:
            grown = out | (grown & within)
        if np.array_equal(grown, out):
            break
        out = grown
    return out


def fill_holes(mask):
    """``scipy.ndimage.binary_fill_holes(mask)``: the mask with every empty region that does
    not reach the grid's edge (4-connected, as scipy's default structure) filled."""
    mask = np.asarray(mask, dtype=bool)
    empty_labels, count = label(~mask, connectivity=4)
    if count == 0:
        return mask.copy()
    edge = np.unique(np.concatenate([empty_labels[0], empty_labels[-1], empty_labels[:, 0], empty_labels[:, -1]]))
    outside = np.zeros(count + 1, dtype=bool)
    outside[edge] = True
    outside[0] = False
    return ~outside[empty_labels]
