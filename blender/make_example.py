# Builds the Blender example scene and writes it as a tofsim scene through the add-on's own
# exporter: a textured floor and wall, a turning textured cube, a ball that rolls across, a
# camera that moves and a point and a spot lamp, 24 frames at 24 fps.
#
#   blender --background --factory-startup --python blender/make_example.py -- OUTDIR
#
# writes OUTDIR/scene.toml, scene.gltf, scene.bin and the textures (examples/blender_animation is
# made this way; the add-on's test makes it again and checks it against Blender).
import math
import os
import sys

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from tofsim_blender import export  # noqa: E402

FRAME_START, FRAME_END = 1, 24


def checker_image(name, size, squares, dark, light):
    """A size x size checkerboard image of `squares` per side (values in [0, 1], grey)."""
    image = bpy.data.images.new(name, size, size, alpha=False)
    index = (np.arange(size) * squares // size)
    board = np.where((index[:, None] + index[None, :]) % 2 == 0, light, dark)
    pixels = np.ones((size, size, 4), dtype=np.float32)
    pixels[..., :3] = board[..., None]
    image.pixels.foreach_set(pixels.ravel())
    image.file_format = "PNG"
    return image


def textured_material(name, image):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    bsdf = material.node_tree.nodes["Principled BSDF"]
    texture = material.node_tree.nodes.new("ShaderNodeTexImage")
    texture.image = image
    material.node_tree.links.new(texture.outputs["Color"], bsdf.inputs["Base Color"])
    return material


def plain_material(name, grey):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    material.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (grey, grey, grey, 1.0)
    return material


def key(obj, frame, **values):
    for attribute, value in values.items():
        setattr(obj, attribute, value)
        obj.keyframe_insert(data_path=attribute, frame=frame)


def build_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 160, 120, 100
    scene.render.fps, scene.render.fps_base = 24, 1.0
    scene.frame_start, scene.frame_end = FRAME_START, FRAME_END

    floor_texture = checker_image("floor_checker", 256, 8, 0.2, 0.8)
    wall_texture = checker_image("wall_checker", 256, 4, 0.4, 0.9)
    cube_texture = checker_image("cube_checker", 128, 2, 0.1, 0.7)

    bpy.ops.mesh.primitive_plane_add(size=6.0, location=(0, 0, 0))
    floor = bpy.context.object
    floor.name = "floor"
    floor.data.materials.append(textured_material("floor", floor_texture))

    bpy.ops.mesh.primitive_plane_add(size=6.0, location=(0, 2.0, 1.5), rotation=(math.pi / 2, 0, 0))
    wall = bpy.context.object
    wall.name = "wall"
    wall.data.materials.append(textured_material("wall", wall_texture))

    bpy.ops.mesh.primitive_cube_add(size=0.6, location=(-0.6, 0.4, 0.3))
    cube = bpy.context.object
    cube.name = "cube"
    cube.data.materials.append(textured_material("cube", cube_texture))
    key(cube, FRAME_START, rotation_euler=(0, 0, 0))
    key(cube, FRAME_END, rotation_euler=(0, 0, math.pi / 2))

    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.25, location=(0.4, -0.6, 0.25), segments=32, ring_count=16)
    ball = bpy.context.object
    ball.name = "ball"
    ball.data.materials.append(plain_material("ball", 0.85))
    bpy.ops.object.shade_smooth()
    key(ball, FRAME_START, location=(0.4, -0.6, 0.25))
    key(ball, FRAME_END, location=(1.0, 0.4, 0.25))

    camera_data = bpy.data.cameras.new("camera")
    camera_data.lens, camera_data.sensor_width = 30.0, 36.0
    camera = bpy.data.objects.new("camera", camera_data)
    scene.collection.objects.link(camera)
    scene.camera = camera
    key(camera, FRAME_START, location=(0.0, -4.0, 1.6), rotation_euler=(math.radians(75), 0, 0))
    key(camera, FRAME_END, location=(0.8, -3.6, 1.5), rotation_euler=(math.radians(76), 0, math.radians(10)))

    point = bpy.data.objects.new("point_lamp", bpy.data.lights.new("point_lamp", "POINT"))
    point.data.energy = 100.0
    point.location = (-1.5, -1.5, 2.5)
    scene.collection.objects.link(point)
    spot = bpy.data.objects.new("spot_lamp", bpy.data.lights.new("spot_lamp", "SPOT"))
    spot.data.energy = 200.0
    spot.data.spot_size = math.radians(60)
    spot.location = (1.5, -2.0, 2.5)
    spot.rotation_euler = (math.radians(40), 0, math.radians(30))
    scene.collection.objects.link(spot)
    # Linear keys, as the test's interpolation-free comparison assumes nothing else.
    for obj in (cube, ball, camera):
        for curve in obj.animation_data.action.fcurves:
            for point_key in curve.keyframe_points:
                point_key.interpolation = "LINEAR"
    return scene


def write_example(folder, settings=None):
    build_scene()
    # The lamps are the illuminators here (a 100 W point lamp is 5435 cd: 1.1 W).
    settings = settings or {"noise": True, "use_scene_lights": True, "power_w_per_intensity": 2e-4}
    return export.write_scene(folder, FRAME_START, FRAME_END, settings)


if __name__ == "__main__":
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    print(write_example(os.path.abspath(args[0] if args else os.path.join(HERE, "..", "examples", "blender_animation"))))
