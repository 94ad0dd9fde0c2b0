"""semfuse: learned semantic multi-sensor depth map fusion.

Open a dataset (or build one from NumPy arrays), fuse each sensor into its own semantic TSDF
volume, reconstruct the scene with a trained model, simulate labelled rooms and score results
against ground truth. Every volume is a read-only NumPy array [z, y, x(, label)] over the
library's storage (``np.array(v)`` copies it); voxel (i, j, k) = (x, y, z) has its centre at
``grid.origin + grid.voxel_size * (i, j, k)`` in world metres, z up. Long calls release the GIL
and take an optional ``progress(stage, done, total)`` callback. See docs/python.md.

    >>> import semfuse as sf
    >>> ds = sf.open_dataset("../shared/data/7scenes-50")
    >>> fused = sf.fuse(ds, voxel_size=0.02)
    >>> fused.tsdf.shape            # (nz, ny, nx)
"""
from ._semfuse import (  # noqa: F401
    Dataset,
    Frame,
    Fusion,
    Grid,
    IoError,
    LabelVolume,
    Model,
    ModelError,
    Reconstruction,
    Sensor,
    __version__,
    evaluate,
    fuse,
    open_dataset,
    set_threads,
    simulate_room,
)

__all__ = [
    "Dataset", "Frame", "Fusion", "Grid", "IoError", "LabelVolume", "Model", "ModelError",
    "Reconstruction", "Sensor", "evaluate", "fuse", "open_dataset", "set_threads", "simulate_room",
]
