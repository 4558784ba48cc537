"""The group figure's fixed margins: the axes sit at the stated distances [in] from the edges and from each other."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from jumper.output.group_panels import EDGES, HEIGHT, WIDTH, margins


@pytest.mark.parametrize("columns", [
    1,  # one support (the drop jumps' double support)
    2,  # right and left (a run, a sprint)
    3,  # right, left and double
])
def test_margins_put_the_axes_at_the_stated_distances(columns):
    fig = Figure(figsize=(WIDTH * columns, HEIGHT))
    ax = fig.subplots(4, columns, squeeze=False)
    fig.subplots_adjust(**margins(columns))
    # axes boxes in inches: [x0, y0, x1, y1] per axes, rows from the top
    box = np.array([[a.get_position().extents for a in row] for row in ax]) * np.tile([WIDTH * columns, HEIGHT], 2)
    # round-off of a few fractions of a figure ~10 in wide: 1e-12 in is far below a pixel (1/80 in)
    tol = 1e-12
    np.testing.assert_allclose(box[:, 0, 0], EDGES["left"], atol=tol)
    np.testing.assert_allclose(WIDTH * columns - box[:, -1, 2], EDGES["right"], atol=tol)
    np.testing.assert_allclose(box[-1, :, 1], EDGES["bottom"], atol=tol)
    np.testing.assert_allclose(HEIGHT - box[0, :, 3], EDGES["top"], atol=tol)
    np.testing.assert_allclose(box[:, 1:, 0] - box[:, :-1, 2], EDGES["column_gap"], atol=tol)
    np.testing.assert_allclose(box[:-1, :, 1] - box[1:, :, 3], EDGES["row_gap"], atol=tol)
