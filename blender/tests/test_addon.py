# The Blender add-on, headless, against Blender itself:
#
#   blender --background --factory-startup --python-exit-code 1 --python blender/tests/test_addon.py -- OUTDIR
#
# (TOFSIM names the tofsim executable). It builds the example scene (blender/make_example.py),
# renders it with bpy.ops.tofsim.render_dataset, and checks the dataset against Blender's own
# answers: gt_depth against scene.ray_cast through the pixel centres, camera_to_world against
# the camera's matrix_world, the focal length against the camera's angle, and the optical flow
# of moving objects against their matrix_world at the next frame.
import json
import math
import os
import shutil
import sys
import unittest

import bpy
import numpy as np
from mathutils import Vector

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
import make_example  # noqa: E402
import tofsim_blender  # noqa: E402
from tofsim_blender import export  # noqa: E402

ARGS = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
OUT = os.path.abspath(ARGS[0] if ARGS else "/tmp/tofsim_blender_test")
STEP = 3  # every third pixel in each direction is cast by Blender


def pixel_ray(meta, camera, u, v):
    """Origin and direction (Blender world) of pixel (u, v)'s centre ray, OpenCV intrinsics."""
    d = Vector(((u - meta["cx"]) / meta["fx"], -(v - meta["cy"]) / meta["fy"], -1.0))  # camera: -Z forward, +Y up
    m = camera.matrix_world
    return m.translation.copy(), (m.to_3x3() @ d).normalized()


def opencv_depth(camera, point):
    m = camera.matrix_world
    forward = -(m.to_3x3() @ Vector((0, 0, 1))).normalized()
    return (point - m.translation).dot(forward)


def project(meta, camera, point):
    """Pixel coordinates (u right, v down) of a world point seen by the camera."""
    local = camera.matrix_world.inverted() @ point
    x, y, z = local.x / -local.z, -local.y / -local.z, -local.z
    return meta["fx"] * x + meta["cx"], meta["fy"] * y + meta["cy"], z


class AddonAgainstBlender(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(OUT, ignore_errors=True)  # the test's own folder: a new run each time
        tofsim_blender.register()
        cls.scene = make_example.build_scene()
        s = cls.scene.tofsim
        s.noise = False
        s.channels = "gt_depth,gt_distance,distance,valid,object_id,flow,scene_flow"
        result = bpy.ops.tofsim.render_dataset(output_dir=OUT, frame_start=make_example.FRAME_START,
                                               frame_end=make_example.FRAME_END)
        assert result == {"FINISHED"}, result
        with open(os.path.join(OUT, "meta.json")) as f:
            cls.meta = json.load(f)
        cls.camera = cls.scene.camera

    def frames(self):
        return [0, len(self.meta["frames"]) // 2, len(self.meta["frames"]) - 1]

    def test_the_dataset_has_every_frame_and_blenders_image_size(self):
        self.assertEqual(len(self.meta["frames"]), make_example.FRAME_END - make_example.FRAME_START + 1)
        self.assertEqual((self.meta["width"], self.meta["height"]), export.image_size(self.scene))
        for k in range(len(self.meta["frames"])):
            self.assertTrue(os.path.isfile(os.path.join(OUT, "gt_depth", "{:06d}.npy".format(k))))
        # tofsim frame k is Blender frame start + k, its ground truth at that frame's time.
        fps = export.frames_per_second(self.scene)
        for k, frame in enumerate(self.meta["frames"]):
            self.assertAlmostEqual(frame["gt_time_s"], (make_example.FRAME_START + k) / fps, places=12)

    def test_the_focal_length_is_blenders_field_of_view(self):
        width = self.meta["width"]
        fx = width / 2 / math.tan(self.camera.data.angle_x / 2)  # sensor fit: horizontal (wider than high)
        self.assertAlmostEqual(self.meta["fx"] / fx, 1.0, places=6)
        self.assertAlmostEqual(self.meta["fy"] / fx, 1.0, places=6)

    def test_camera_to_world_is_the_cameras_matrix_world(self):
        for k in self.frames():
            self.scene.frame_set(make_example.FRAME_START + k)
            expected = np.array(export.opencv_camera_to_world(self.camera))
            got = np.array(self.meta["frames"][k]["camera_to_world"])
            np.testing.assert_allclose(got, expected, atol=2e-6, err_msg="frame {}".format(k))

    def test_gt_depth_is_blenders_ray_cast_through_pixel_centres(self):
        for k in self.frames():
            self.scene.frame_set(make_example.FRAME_START + k)
            depsgraph = bpy.context.evaluated_depsgraph_get()
            depth = np.load(os.path.join(OUT, "gt_depth", "{:06d}.npy".format(k)))
            errors, disagree, cast = [], 0, 0
            for v in range(0, self.meta["height"], STEP):
                for u in range(0, self.meta["width"], STEP):
                    origin, direction = pixel_ray(self.meta, self.camera, u, v)
                    hit, location, _, _, _, _ = self.scene.ray_cast(depsgraph, origin, direction)
                    cast += 1
                    if hit != (depth[v, u] > 0):
                        disagree += 1  # a ray that grazes an edge
                    elif hit:
                        errors.append(abs(depth[v, u] - opencv_depth(self.camera, location)))
            errors = np.array(errors)
            self.assertLess(disagree, 0.005 * cast, "frame {}: {} of {} rays hit in one only".format(k, disagree, cast))
            self.assertGreater(len(errors), 0.9 * cast)
            print("frame {}: {} rays, {} hit in one only; |gt_depth - ray_cast| median {:.2g} m, max {:.2g} m".format(
                k, cast, disagree, np.median(errors), errors.max()))
            self.assertLess(np.median(errors), 2e-5, "frame {}".format(k))
            self.assertLess(np.percentile(errors, 99.5), 1e-4, "frame {}".format(k))

    def test_flow_of_moving_objects_is_where_blender_puts_them_next_frame(self):
        ids = {name: i for i, name in enumerate([self.meta["scene"]["object"][0]["name"]])}
        self.assertEqual(ids, {"blender": 0})
        for k in self.frames()[:-1]:
            f = make_example.FRAME_START + k
            flow = np.load(os.path.join(OUT, "flow", "{:06d}.npy".format(k)))
            self.scene.frame_set(f)
            depsgraph = bpy.context.evaluated_depsgraph_get()
            checked, worst = 0, 0.0
            for v in range(0, self.meta["height"], STEP):
                for u in range(0, self.meta["width"], STEP):
                    origin, direction = pixel_ray(self.meta, self.camera, u, v)
                    hit, location, _, _, obj, _ = self.scene.ray_cast(depsgraph, origin, direction)
                    if not hit or obj.name not in ("ball", "cube") or not np.isfinite(flow[v, u, 0]):
                        continue
                    obj = bpy.data.objects[obj.name]  # the original: its matrix_world follows frame_set
                    local = obj.matrix_world.inverted() @ location
                    self.scene.frame_set(f + 1)
                    nu, nv, _ = project(self.meta, self.camera, obj.matrix_world @ local)
                    self.scene.frame_set(f)
                    self.assertAlmostEqual(flow[v, u, 0], nu - u, delta=0.005, msg="frame {} pixel {},{}".format(k, u, v))
                    self.assertAlmostEqual(flow[v, u, 1], nv - v, delta=0.005, msg="frame {} pixel {},{}".format(k, u, v))
                    worst = max(worst, abs(flow[v, u, 0] - (nu - u)), abs(flow[v, u, 1] - (nv - v)))
                    checked += 1
            print("frame {}: flow of {} moving-object pixels within {:.2g} px of Blender's".format(k, checked, worst))
            self.assertGreater(checked, 20, "frame {}".format(k))

    def test_paths_are_tofsims_default_unless_set(self):
        settings = {"bounces": 2, "indirect_samples": 0}
        text = export.scene_toml(self.scene, 1, 2, settings)
        self.assertIn("bounces = 2", text)
        self.assertNotIn("indirect_samples", text)  # tofsim's default for two bounces
        settings["indirect_samples"] = 32
        self.assertIn("indirect_samples = 32", export.scene_toml(self.scene, 1, 2, settings))
        self.assertEqual(self.scene.tofsim.indirect_samples, 0)  # the panel's default

    def test_a_missing_tofsim_is_a_clear_error(self):
        kept = os.environ.get("TOFSIM")
        os.environ["TOFSIM"] = "/nonexistent/tofsim"
        try:
            with self.assertRaisesRegex(RuntimeError, "TOFSIM"):
                bpy.ops.tofsim.render_dataset(output_dir=os.path.join(OUT, "never"), frame_start=1, frame_end=2)
        finally:
            if kept is None:
                del os.environ["TOFSIM"]
            else:
                os.environ["TOFSIM"] = kept


if __name__ == "__main__":
    result = unittest.main(argv=[sys.argv[0], "-v"], exit=False).result
    sys.exit(0 if result.wasSuccessful() else 1)
