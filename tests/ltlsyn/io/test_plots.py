"""Figures: what is drawn, checked on the rendered pixels."""


def test_the_tube_of_a_loop_leaves_its_inside_unpainted():
    """Rendered, not asserted on the geometry: the pixel at the loop's centre stays white."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ltlsyn.io.plots import tube_patches

    t = np.linspace(0, 2 * np.pi, 400)
    loop = np.c_[np.cos(t), np.sin(t)]
    fig = Figure(figsize=(2, 2), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(-1.5, 1.5)
    ax.set_ylim(-1.5, 1.5)
    ax.axis("off")
    for patch in tube_patches([loop], 0.2, facecolor="black"):
        ax.add_patch(patch)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    image = np.asarray(canvas.buffer_rgba())[:, :, :3]
    centre = image[100, 100]
    on_the_loop = image[100, 100 + int(100 / 1.5)]  # x = 1
    assert centre.min() > 250 and on_the_loop.max() < 5
