# The tofsim Blender add-on: renders the open scene's animation to a tofsim dataset (depth,
# amplitude, phase images, ground truth, poses and flow) through glTF and tofsim's from_model.
# Install: Edit > Preferences > Add-ons > Install... (a zip of this folder), or put this folder
# into Blender's scripts/addons. The tofsim executable comes from the TOFSIM environment
# variable, else from PATH. docs/blender.md says how frames and times match.
bl_info = {
    "name": "tofsim: time-of-flight datasets",
    "author": "the tofsim authors",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Render > tofsim",
    "description": "Render the scene's animation as a time-of-flight camera sees it, with ground truth",
    "category": "Render",
}

from . import ui


def register():
    ui.register()


def unregister():
    ui.unregister()
