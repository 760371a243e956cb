# From a Blender scene to a tofsim scene and dataset, without any UI: the glTF export, the
# scene file that takes its camera, lamps and animation with from_model, and the tofsim run.
# The operator (ui.py), the example's generator and the tests all come through here.
import os
import shutil
import subprocess
import time

import bpy

GLTF_NAME = "scene.gltf"
MODEL_OBJECT = "blender"  # the [[object]] that holds the exported file


class TofsimError(RuntimeError):
    """tofsim could not be found or refused the scene (its message says why)."""


def tofsim_executable():
    """The tofsim to run: $TOFSIM, else `tofsim` on PATH."""
    path = os.environ.get("TOFSIM") or shutil.which("tofsim")
    if not path or not os.path.isfile(path) or not os.access(path, os.X_OK):
        raise TofsimError("no tofsim executable: set the TOFSIM environment variable to it, or put it on PATH")
    return path


def frames_per_second(scene):
    return scene.render.fps / scene.render.fps_base


def image_size(scene):
    """The rendered image's size in pixels (resolution times its percentage)."""
    percent = scene.render.resolution_percentage / 100.0
    return (max(1, round(scene.render.resolution_x * percent)), max(1, round(scene.render.resolution_y * percent)))


def export_gltf(scene_folder, frame_start, frame_end):
    """Exports the open scene as scene_folder/scene.gltf (+ .bin and textures): Y up, cameras,
    punctual lights, and the animation sampled at every frame from frame_start to frame_end."""
    scene = bpy.context.scene
    os.makedirs(scene_folder, exist_ok=True)
    kept = (scene.frame_start, scene.frame_end, scene.frame_current)
    scene.frame_start, scene.frame_end = frame_start, frame_end
    try:
        bpy.ops.export_scene.gltf(
            filepath=os.path.join(scene_folder, GLTF_NAME),
            export_format="GLTF_SEPARATE",
            export_yup=True,
            export_cameras=True,
            export_lights=True,
            export_animations=True,
            export_frame_range=True,
            export_force_sampling=True,  # one key per frame: what Blender shows at every frame
            export_optimize_animation_size=False,
            export_apply=True,  # modifiers applied, as rendered
            export_image_format="AUTO",
            export_materials="EXPORT",
            export_texcoords=True,
            export_normals=True,
            use_selection=False,
        )
    finally:
        scene.frame_start, scene.frame_end = kept[0], kept[1]
        scene.frame_set(kept[2])


def toml_string(text):
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def scene_toml(scene, frame_start, frame_end, settings):
    """The tofsim scene file of an exported Blender scene: its active camera (pose, field of
    view, animation) and resolution, Blender's frames frame_start .. frame_end at their own
    times, and the add-on's settings (a dict: preset, modulation_frequency_mhz, noise, bounces,
    indirect_samples, use_scene_lights, power_w_per_intensity, extra)."""
    camera = scene.camera
    if camera is None:
        raise TofsimError("the scene has no active camera")
    fps = frames_per_second(scene)
    width, height = image_size(scene)
    lines = [
        "# Written by the tofsim Blender add-on: Blender frames {} .. {} at {:g} fps.".format(frame_start, frame_end,
                                                                                           fps),
        "# tofsim frame k is Blender frame {} + k; its ground truth is at that frame's time.".format(frame_start),
        "format = 1",
        "",
        "[sensor]",
    ]
    preset = settings.get("preset", "")
    if preset:
        lines.append("preset = " + toml_string(preset))
    else:
        lines.append("resolution = [{}, {}]".format(width, height))
        lines.append("modulation_frequency_hz = {:.6g}".format(settings.get("modulation_frequency_mhz", 20.0) * 1e6))
    lines.append("frame_rate_hz = {!r}".format(float(fps)))
    lines.append("noise = " + ("true" if settings.get("noise", True) else "false"))
    bounces = int(settings.get("bounces", 0))
    if bounces > 0:
        lines += ["", "[sampling]", "bounces = {}".format(bounces)]
        paths = int(settings.get("indirect_samples", 0))
        if paths > 0:  # else tofsim's default for the estimator and bounces
            lines.append("indirect_samples = {}".format(paths))
    lines += [
        "",
        "[sequence]",
        "frames = {}".format(frame_end - frame_start + 1),
        # glTF keys are at frame / fps (the exporter's times): Blender frame f is time f / fps.
        "start_time_s = {!r}".format(frame_start / fps),
        'time_origin = "ground_truth"',
        "",
        "[camera]",
        "from_model = {{ object = {}, name = {} }}".format(toml_string(MODEL_OBJECT), toml_string(camera.name)),
    ]
    if settings.get("use_scene_lights", False):
        for obj in scene.objects:
            if obj.type == "LIGHT" and obj.data.type in ("POINT", "SPOT") and not obj.hide_render:
                lines += ["", "[[light]]",
                          "from_model = {{ object = {}, name = {} }}".format(toml_string(MODEL_OBJECT),
                                                                           toml_string(obj.name)),
                          "power_w_per_intensity = {!r}".format(float(settings.get("power_w_per_intensity", 1.0)))]
    # glTF is Y up; turned by +90 degrees about x, its frame is Blender's (Z up), so that tofsim's
    # world coordinates (poses, scene flow) are Blender's.
    lines += ["", "[[object]]", "name = " + toml_string(MODEL_OBJECT), "file = " + toml_string(GLTF_NAME),
              "orientation = { axis = [1.0, 0.0, 0.0], angle_deg = 90.0 }"]
    return "\n".join(lines) + "\n"


def write_scene(scene_folder, frame_start, frame_end, settings):
    """Exports the open scene and writes scene_folder/scene.toml; returns its path."""
    export_gltf(scene_folder, frame_start, frame_end)
    path = os.path.join(scene_folder, "scene.toml")
    with open(path, "w") as f:
        f.write(scene_toml(bpy.context.scene, frame_start, frame_end, settings))
    return path


def render_dataset(output_dir, frame_start, frame_end, settings, progress=None):
    """Renders Blender frames frame_start .. frame_end into output_dir (tofsim's layout, with
    the scene it rendered under output_dir/scene). `progress(done, total)` is called while
    tofsim works. Returns output_dir; raises TofsimError with tofsim's message on failure."""
    tofsim = tofsim_executable()
    if frame_end < frame_start:
        raise TofsimError("frame_end {} is before frame_start {}".format(frame_end, frame_start))
    scene_file = write_scene(os.path.join(output_dir, "scene"), frame_start, frame_end, settings)
    command = [tofsim, "render", scene_file, "-o", output_dir, "-q"]
    for item in settings.get("extra", "").split():
        command += ["--set", item]
    channels = settings.get("channels", "")
    if channels:
        command += ["--channels", channels]
    formats = settings.get("formats", "")
    if formats:
        command += ["--format", formats]
    total = frame_end - frame_start + 1
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Progress: the frames whose files are complete (tofsim writes each file atomically).
    watched = os.path.join(output_dir, "gt_distance")
    while process.poll() is None:
        time.sleep(0.2)
        if progress:
            done = len([n for n in os.listdir(watched) if n.endswith(".npy")]) if os.path.isdir(watched) else 0
            progress(min(done, total), total)
    out, err = process.communicate()
    if process.returncode != 0:
        raise TofsimError("tofsim failed (exit status {}):\n{}".format(process.returncode, err.strip() or out.strip()))
    if progress:
        progress(total, total)
    return output_dir


def opencv_camera_to_world(camera_object):
    """The OpenCV camera frame (x right, y down, z forward) of a Blender camera (which looks along
    its -Z with +Y up) as a 4 x 4 list of rows, in Blender's world frame: what tofsim's
    camera_to_world is for a scene this add-on wrote."""
    m = camera_object.matrix_world
    flip = (1, -1, -1, 1)  # the columns of camera y and z
    return [[m[r][c] * flip[c] for c in range(4)] for r in range(4)]
