"""tofsim: a simulator of time-of-flight (PMD / AMCW) cameras.

    import tofsim
    sim = tofsim.Simulator("scene.toml", overrides={"sensor.noise": False}, seed=7)
    sim.frame_count                      # sequence.frames
    frame = sim.render(3)                # dict: channel name -> numpy array
    frame["distance"]                    # float32 (H, W), metres; same bytes as the CLI's npy
    sim.meta                             # dict, as meta.json

    def add_bias(channels, params):      # a stage written in Python
        channels["distance"] += params["bias_m"]
    tofsim.register_stage("add_bias", add_bias)   # [[pipeline]] stage = "add_bias"

    # A long sequence on a Dask cluster, into one output folder (see render_on_dask):
    tofsim.render_on_dask(client, "scene.toml", "out/", chunk_size=16)

Errors in a scene raise tofsim.SceneError (a ValueError) with FILE:LINE:COL.
"""
import os as _os
import sys as _sys

# C++ stage plugins (`plugin = "lib.so"`) resolve tofsim's symbols from the module: load it
# with global symbols.
_flags = _sys.getdlopenflags()
_sys.setdlopenflags(_flags | _os.RTLD_GLOBAL)
try:
    from ._tofsim import SceneError, Simulator, register_stage  # noqa: E402
finally:
    _sys.setdlopenflags(_flags)

from .distributed import render_on_dask  # noqa: E402

__all__ = ["Simulator", "SceneError", "register_stage", "render_on_dask"]
