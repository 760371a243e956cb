# The add-on's Blender side: the settings (one property group per scene), the panel in the
# render properties, and the operator bpy.ops.tofsim.render_dataset.
import json
import subprocess

import bpy

from . import export


def preset_items(self, context):
    # The cameras tofsim knows, asked of the executable once; none when it cannot be found.
    global _presets
    if _presets is None:
        _presets = [(NO_PRESET, "none (the scene's own camera)", "resolution and field of view from Blender's camera")]
        try:
            listed = subprocess.run([export.tofsim_executable(), "presets", "--json"], capture_output=True,
                                    text=True, timeout=20)
            for p in json.loads(listed.stdout):
                _presets.append((p["name"], p["name"], p.get("camera", "")))
        except (export.TofsimError, OSError, ValueError, subprocess.SubprocessError):
            pass
    return _presets


_presets = None
NO_PRESET = "NONE"


class TofsimSettings(bpy.types.PropertyGroup):
    preset: bpy.props.EnumProperty(name="Preset", items=preset_items,
                                   description="a real camera's sensor, optics and illuminator (tofsim presets)")
    modulation_frequency_mhz: bpy.props.FloatProperty(name="Modulation (MHz)", default=20.0, min=0.001, max=10000.0)
    noise: bpy.props.BoolProperty(name="Sensor noise", default=True,
                                  description="shot and read noise; off gives the noise-free measurement")
    bounces: bpy.props.IntProperty(name="Bounces", default=0, min=0, max=8,
                                   description="indirect reflections (multipath); 0: direct light only")
    indirect_samples: bpy.props.IntProperty(
        name="Paths", default=0, min=0, max=4096,
        description="light paths per camera sample when bounces > 0; 0: tofsim's default (24 for one bounce, "
                    "48 for more)")
    use_scene_lights: bpy.props.BoolProperty(
        name="Lamps as illuminators", default=False,
        description="point and spot lamps become the camera's illuminators (else one at the lens)")
    power_w_per_intensity: bpy.props.FloatProperty(
        name="W per candela", default=2e-4, min=0.0,
        description="illuminator power per glTF candela of the lamps (2e-4: a 100 W Blender point lamp, 5435 cd, "
                    "becomes a 1.1 W illuminator)")
    channels: bpy.props.StringProperty(
        name="Channels", default="",
        description="comma-separated tofsim channels (empty: the standard ones); e.g. add flow,scene_flow")
    extra: bpy.props.StringProperty(name="Overrides", default="",
                                    description="space-separated KEY=VALUE scene overrides, as tofsim --set")
    output_dir: bpy.props.StringProperty(name="Output", default="//tofsim_dataset", subtype="DIR_PATH")


def settings_dict(settings):
    out = {name: getattr(settings, name) for name in (
        "preset", "modulation_frequency_mhz", "noise", "bounces", "indirect_samples", "use_scene_lights",
        "power_w_per_intensity", "channels", "extra")}
    if out["preset"] == NO_PRESET:
        out["preset"] = ""
    return out


class TOFSIM_OT_render_dataset(bpy.types.Operator):
    """Render the scene's animation as a time-of-flight dataset with tofsim"""
    bl_idname = "tofsim.render_dataset"
    bl_label = "Render ToF dataset"

    output_dir: bpy.props.StringProperty(name="Output", default="", subtype="DIR_PATH",
                                         description="empty: the panel's output folder")
    frame_start: bpy.props.IntProperty(name="Start", default=-1, description="-1: the scene's frame_start")
    frame_end: bpy.props.IntProperty(name="End", default=-1, description="-1: the scene's frame_end")

    def execute(self, context):
        scene = context.scene
        settings = scene.tofsim
        output = bpy.path.abspath(self.output_dir or settings.output_dir)
        start = scene.frame_start if self.frame_start < 0 else self.frame_start
        end = scene.frame_end if self.frame_end < 0 else self.frame_end
        wm = context.window_manager
        wm.progress_begin(0, max(1, end - start + 1))

        def progress(done, total):
            wm.progress_update(done)
            print("tofsim: {}/{} frames".format(done, total), flush=True)

        try:
            export.render_dataset(output, start, end, settings_dict(settings), progress)
        except export.TofsimError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        self.report({"INFO"}, "tofsim: frames {} .. {} written to {}".format(start, end, output))
        return {"FINISHED"}


class TOFSIM_PT_panel(bpy.types.Panel):
    bl_label = "tofsim"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"

    def draw(self, context):
        s = context.scene.tofsim
        layout = self.layout
        layout.prop(s, "preset")
        if s.preset == NO_PRESET:
            layout.prop(s, "modulation_frequency_mhz")
        layout.prop(s, "noise")
        layout.prop(s, "bounces")
        if s.bounces > 0:
            layout.prop(s, "indirect_samples")
        layout.prop(s, "use_scene_lights")
        if s.use_scene_lights:
            layout.prop(s, "power_w_per_intensity")
        layout.prop(s, "channels")
        layout.prop(s, "extra")
        layout.prop(s, "output_dir")
        layout.operator(TOFSIM_OT_render_dataset.bl_idname, icon="RENDER_ANIMATION")


classes = (TofsimSettings, TOFSIM_OT_render_dataset, TOFSIM_PT_panel)


def register():
    for c in classes:
        bpy.utils.register_class(c)
    bpy.types.Scene.tofsim = bpy.props.PointerProperty(type=TofsimSettings)


def unregister():
    del bpy.types.Scene.tofsim
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
