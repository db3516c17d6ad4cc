"""birs_planner.grid.morphology against scipy: the same labels, boxes, dilations and filled holes."""
import numpy as np
import pytest
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components as scipy_components

from birs_planner.grid.morphology import connected_components, dilate, fill_holes, find_objects, label


def masks(seed, shape=(60, 80)):
    """Random masks from sparse to dense, with long snakes (many label passes)."""
    rng = np.random.default_rng(seed)
    for density in (0.05, 0.3, 0.55, 0.8):
        yield rng.random(shape) < density
    snake = np.zeros(shape, dtype=bool)
    snake[1::4, 1:-1] = True
    snake[1:-1, 1] = False
    for k, r in enumerate(range(1, shape[0] - 4, 4)):  # a serpentine: one region end to end
        snake[r:r + 5, -2 if k % 2 == 0 else 1] = True
    yield snake


@pytest.mark.parametrize("seed", range(4))
def test_connected_components_number_components_as_scipy_does(seed):
    rng = np.random.default_rng(seed)
    n = 300
    src, dst = rng.integers(0, n, 200), rng.integers(0, n, 200)  # sparse: many components, some chains
    chain = np.arange(100, 160)
    src, dst = np.concatenate([src, chain[:-1]]), np.concatenate([dst, chain[1:]])
    labels, count = connected_components(n, src, dst)
    graph = coo_matrix((np.ones(src.size), (src, dst)), shape=(n, n))
    expected_count, expected = scipy_components(graph, directed=False)
    assert count == expected_count
    np.testing.assert_array_equal(labels, expected)
    assert connected_components(0, [], [])[1] == 0


@pytest.mark.parametrize("seed", range(3))
def test_label_and_find_objects_equal_scipy(seed):
    structures = {8: np.ones((3, 3)), 4: None}
    for mask in masks(seed):
        for connectivity, structure in structures.items():
            labels, count = label(mask, connectivity)
            expected, expected_count = ndimage.label(mask, structure=structure)
            assert count == expected_count
            np.testing.assert_array_equal(labels, expected)
            assert find_objects(labels, count) == ndimage.find_objects(expected)
    snake_labels, snake_count = label(list(masks(seed))[-1])
    assert snake_count == 1 and snake_labels.max() == 1


def test_label_of_empty_and_full_masks_and_bad_input():
    labels, count = label(np.zeros((4, 5), dtype=bool))
    assert count == 0 and not labels.any() and find_objects(labels, 0) == []
    labels, count = label(np.ones((4, 5), dtype=bool))
    assert count == 1 and (labels == 1).all()
    assert find_objects(np.array([[0, 2]]), 2) == [None, (slice(0, 1), slice(1, 2))]
    with pytest.raises(ValueError, match="connectivity must be 4 or 8"):
        label(np.ones((2, 2), dtype=bool), connectivity=6)
    with pytest.raises(ValueError, match="2-D"):
        label(np.ones(3, dtype=bool))


@pytest.mark.parametrize("seed", range(3))
def test_dilate_equals_scipy_binary_dilation(seed):
    yy, xx = np.mgrid[-2:3, -2:3]
    disk = xx * xx + yy * yy <= 4
    lopsided = np.zeros((3, 5), dtype=bool)
    lopsided[1, 2:] = lopsided[0, 2] = True  # not symmetric: the offsets' direction matters
    for mask in masks(seed):
        sparse = mask & (np.random.default_rng(seed).random(mask.shape) < 0.1)
        for structure in (None, disk, lopsided):
            np.testing.assert_array_equal(dilate(sparse, structure),
                                          ndimage.binary_dilation(sparse, structure=structure))
        # geodesic: grows through ``within`` only, several iterations
        seed_cells = sparse & mask
        np.testing.assert_array_equal(dilate(seed_cells, iterations=6, within=mask),
                                      ndimage.binary_dilation(seed_cells, iterations=6, mask=mask))
    with pytest.raises(ValueError, match="odd sides"):
        dilate(np.ones((3, 3), dtype=bool), np.ones((2, 2), dtype=bool))


@pytest.mark.parametrize("seed", range(3))
def test_fill_holes_equals_scipy(seed):
    ring = np.zeros((9, 9), dtype=bool)
    ring[2:7, 2:7] = True
    ring[3:6, 3:6] = False
    assert fill_holes(ring)[4, 4] and fill_holes(ring).sum() == 25
    open_ring = ring.copy()
    open_ring[2, 4] = False  # a gap: the inside reaches the edge, nothing to fill
    np.testing.assert_array_equal(fill_holes(open_ring), open_ring)
    for mask in masks(seed, (30, 40)):
        np.testing.assert_array_equal(fill_holes(mask), ndimage.binary_fill_holes(mask))
    assert fill_holes(np.ones((3, 3), dtype=bool)).all()
