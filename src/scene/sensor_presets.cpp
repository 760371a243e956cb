#include "tof/scene/sensor_presets.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

namespace tof {
namespace {

// Documents cited by several presets.
const char* const kAzureHardware =
    "Microsoft Learn, \"Azure Kinect DK hardware specifications\", depth camera supported operating modes "
    "(resolution, field of interest, frame rates, exposure time per mode): "
    "https://learn.microsoft.com/azure/kinect-dk/hardware-specification";
const char* const kAzureDepth =
    "Microsoft Learn, \"Azure Kinect DK depth camera\" (AMCW time of flight, 3.5 um x 3.5 um pixel): "
    "https://learn.microsoft.com/azure/kinect-dk/depth-camera";
const char* const kAzureChip =
    "C. S. Bamji et al., \"1Mpixel 65nm BSI 320MHz demodulated TOF image sensor with 3.5um global shutter pixels and "
    "analog binning\", IEEE ISSCC 2018 (the Azure Kinect's sensor)";
const char* const kAzureFrequencies =
    "modulation frequencies: not published for the Azure Kinect's modes; tofsim's default (20 MHz, 4 phase images) "
    "is kept";
const char* const kAzureExposureSplit =
    "the documented exposure time is per depth frame; how the camera divides it among its raw captures is not "
    "published, so it is split evenly over the 4 phase images";
const char* const kAzureFoI =
    "fov_deg: the horizontal field of interest; with square pixels the vertical angle follows from the resolution "
    "(the documented FoI is the illuminated region, whose shape is not a rectangle)";
const char* const kBlazeDatasheet =
    "Basler, \"blaze-101\" data sheet and product documentation (640 x 480 px, 67 x 51 degrees field of view, Sony "
    "IMX556 DepthSense sensor, 940 nm VCSEL illumination)";
const char* const kBlazeModes =
    "Basler product documentation, \"Operating Mode\" (8 subframes per frame: 4 at 100 MHz, 4 at 15 MHz) and \"Fast "
    "Mode\" (4 subframes, up to 30 fps): https://docs.baslerweb.com/operating-mode, "
    "https://docs.baslerweb.com/fast-mode";
const char* const kSonyImx556 =
    "Sony Semiconductor Solutions, IMX556PLR-C DepthSense ToF image sensor (640 x 480 effective pixels, 10 um unit "
    "cell)";
const char* const kLeftRadiometry =
    "left at tofsim's defaults (not in the documents): quantum efficiency, demodulation contrast, full well, read "
    "noise, aperture (f/1.4 of the derived focal length), light power";

std::vector<SensorPreset> make_presets() {
  std::vector<SensorPreset> p;
  p.push_back(
      {"kinect_v2",
       "Microsoft Kinect v2 (Kinect for Xbox One / Kinect for Windows v2), depth camera",
       "resolution = [512, 424]\n"
       "fov_deg = 70.6\n"
       "pixel_pitch_um = 10.0\n"
       "frame_rate_hz = 30.0\n"
       "modulation_frequencies_hz = [80e6, 16e6, 120e6]\n"
       "phases = 3\n",
       {"C. S. Bamji et al., \"A 0.13 um CMOS system-on-chip for a 512 x 424 time-of-flight image sensor with "
        "multi-frequency photo-demodulation up to 130 MHz and 2 GS/s ADC\", IEEE Journal of Solid-State Circuits "
        "50(1), 2015",
        "Microsoft, Kinect for Windows v2 sensor specifications (depth 512 x 424, 70.6 x 60 degrees, 30 fps)",
        "OpenKinect libfreenect2, depth packet processors (src/*depth_packet_processor*): 9 raw images per depth "
        "frame, 3 modulation frequencies in the ratio 80 : 16 : 120 MHz with 3 phases each (0, 120, 240 "
        "degrees); F. Jaremo Lawin, P.-E. Forssen, H. Ovren, \"Efficient multi-frequency phase unwrapping using "
        "kernel density estimation\", ECCV 2016"},
       {"resolution and 10 um pixel pitch: Bamji et al. 2015",
        "fov_deg 70.6 (horizontal) and 30 fps: Microsoft's specifications; the vertical angle follows from "
        "square pixels (60.7 degrees against the documented 60)",
        "modulation_frequencies_hz and phases: libfreenect2's decoding of the raw stream (frequency order as it "
        "reads them: 80, 16, 120 MHz)",
        "exposure time per raw image: not published; tofsim's default (1 ms) is kept",
        "wavelength: not in the cited documents; tofsim's default (850 nm) is kept", kLeftRadiometry}});
  p.push_back({"azure_kinect_nfov_unbinned",
               "Microsoft Azure Kinect DK, depth mode NFOV unbinned",
               "resolution = [640, 576]\n"
               "fov_deg = 75.0\n"
               "pixel_pitch_um = 3.5\n"
               "frame_rate_hz = 30.0\n"
               "exposure_time_s = 3.2e-3\n",
               {kAzureHardware, kAzureDepth, kAzureChip},
               {"resolution, field of interest 75 x 65 degrees, 30 fps, exposure 12.8 ms: the hardware specifications",
                kAzureFoI, "pixel_pitch_um 3.5: the depth camera page", kAzureExposureSplit, kAzureFrequencies,
                "wavelength: not in the cited documents; tofsim's default (850 nm) is kept", kLeftRadiometry}});
  p.push_back(
      {"azure_kinect_nfov_binned",
       "Microsoft Azure Kinect DK, depth mode NFOV 2x2 binned (binned in software)",
       "resolution = [320, 288]\n"
       "fov_deg = 75.0\n"
       "pixel_pitch_um = 7.0\n"
       "frame_rate_hz = 30.0\n"
       "exposure_time_s = 3.2e-3\n",
       {kAzureHardware, kAzureDepth, kAzureChip},
       {"resolution, field of interest 75 x 65 degrees, 30 fps, exposure 12.8 ms: the hardware specifications",
        kAzureFoI, "pixel_pitch_um 7.0: 2 x 2 of the 3.5 um pixels (one binned pixel collects the light of four)",
        kAzureExposureSplit, kAzureFrequencies,
        "wavelength: not in the cited documents; tofsim's default (850 nm) is kept", kLeftRadiometry}});
  p.push_back({"azure_kinect_wfov_binned",
               "Microsoft Azure Kinect DK, depth mode WFOV 2x2 binned",
               "resolution = [512, 512]\n"
               "fov_deg = 120.0\n"
               "pixel_pitch_um = 7.0\n"
               "frame_rate_hz = 30.0\n"
               "exposure_time_s = 3.2e-3\n",
               {kAzureHardware, kAzureDepth, kAzureChip},
               {"resolution, field of interest 120 x 120 degrees, 30 fps, exposure 12.8 ms: the hardware "
                "specifications",
                "fov_deg 120 as a pinhole camera; the real wide lens is a fisheye whose mapping is not published "
                "(give sensor.distortion from a calibration to model it)",
                "pixel_pitch_um 7.0: 2 x 2 of the 3.5 um pixels", kAzureExposureSplit, kAzureFrequencies,
                "wavelength: not in the cited documents; tofsim's default (850 nm) is kept", kLeftRadiometry}});
  p.push_back({"azure_kinect_wfov_unbinned",
               "Microsoft Azure Kinect DK, depth mode WFOV unbinned",
               "resolution = [1024, 1024]\n"
               "fov_deg = 120.0\n"
               "pixel_pitch_um = 3.5\n"
               "frame_rate_hz = 15.0\n"
               "exposure_time_s = 5.075e-3\n",
               {kAzureHardware, kAzureDepth, kAzureChip},
               {"resolution, field of interest 120 x 120 degrees, 15 fps (its highest), exposure 20.3 ms: the "
                "hardware specifications",
                "fov_deg 120 as a pinhole camera; the real wide lens is a fisheye whose mapping is not published",
                "pixel_pitch_um 3.5: the depth camera page", kAzureExposureSplit, kAzureFrequencies,
                "wavelength: not in the cited documents; tofsim's default (850 nm) is kept", kLeftRadiometry}});
  p.push_back({"basler_blaze_101",
               "Basler blaze-101 (Sony IMX556), standard mode: short and long range combined",
               "resolution = [640, 480]\n"
               "fov_deg = 67.0\n"
               "pixel_pitch_um = 10.0\n"
               "wavelength_nm = 940.0\n"
               "modulation_frequencies_hz = [100e6, 15e6]\n"
               "phases = 4\n",
               {kBlazeDatasheet, kBlazeModes, kSonyImx556},
               {"resolution, fov_deg 67 (horizontal; 51 vertical documented, 52.8 from square pixels), 940 nm: the "
                "blaze-101 data sheet",
                "modulation_frequencies_hz and phases: the Operating Mode page (4 subframes at 100 MHz, 4 at 15 MHz; "
                "their order within the frame is not documented)",
                "pixel_pitch_um 10: the IMX556's unit cell",
                "frame rate: not documented for this 8-subframe mode (30 fps needs fast mode); tofsim's default 30 fps "
                "is kept, set frame_rate_hz for your camera's setting",
                "exposure time per subframe: set by the user on the camera; tofsim's default (1 ms) is kept",
                kLeftRadiometry}});
  p.push_back({"basler_blaze_101_fast",
               "Basler blaze-101 (Sony IMX556), short range with fast mode",
               "resolution = [640, 480]\n"
               "fov_deg = 67.0\n"
               "pixel_pitch_um = 10.0\n"
               "wavelength_nm = 940.0\n"
               "modulation_frequency_hz = 100e6\n"
               "phases = 4\n"
               "frame_rate_hz = 30.0\n",
               {kBlazeDatasheet, kBlazeModes, kSonyImx556},
               {"resolution, fov_deg 67, 940 nm: the blaze-101 data sheet",
                "4 subframes at 100 MHz, 30 fps: the Fast Mode page (Short Range with FastMode enabled)",
                "pixel_pitch_um 10: the IMX556's unit cell",
                "exposure time per subframe: set by the user on the camera; tofsim's default (1 ms) is kept",
                kLeftRadiometry}});
  p.push_back({"pmd_pico_flexx",
               "pmdtechnologies CamBoard pico flexx (Infineon REAL3 IRS1145C)",
               "resolution = [224, 171]\n"
               "fov_deg = 62.0\n"
               "wavelength_nm = 850.0\n"
               "frame_rate_hz = 45.0\n",
               {"pmdtechnologies, \"CamBoard pico flexx\" data sheet / product brief (224 x 171 px, 62 x 45 degrees "
                "field of view, up to 45 fps, 850 nm VCSEL, REAL3 image sensor IRS1145C)"},
               {"resolution, fov_deg 62 (horizontal; 45 vertical documented), 850 nm, 45 fps (its fastest use case): "
                "the data sheet",
                "pixel pitch: not in the cited document; tofsim's default (45 um) is kept, which sets the signal "
                "level through the derived focal length and aperture",
                "modulation frequencies and exposure: depend on the use case and are not listed; tofsim's defaults "
                "(20 MHz, 4 phase images, 1 ms) are kept",
                kLeftRadiometry}});
  p.push_back(
      {"adi_adtf3175",
       "Analog Devices ADTF3175 time-of-flight module (ADSD3100 imager)",
       "resolution = [1024, 1024]\n"
       "fov_deg = 75.0\n"
       "pixel_pitch_um = 3.5\n"
       "wavelength_nm = 940.0\n",
       {"Analog Devices, ADTF3175 data sheet (1024 x 1024 px, 75 x 75 degrees field of view, 940 nm VCSEL "
        "illumination, ADSD3100 imager with 3.5 um pixels)"},
       {"resolution, fov_deg 75, 940 nm and the 3.5 um pixel: the data sheet",
        "frame rate, modulation frequencies and exposure: depend on the chosen mode; tofsim's defaults (30 fps, "
        "20 MHz, 4 phase images, 1 ms) are kept",
        kLeftRadiometry}});
  p.push_back(
      {"melexis_mlx75027",
       "Melexis MLX75027 VGA time-of-flight sensor (the chip; the lens is yours)",
       "resolution = [640, 480]\n"
       "pixel_pitch_um = 10.0\n",
       {"Melexis, MLX75027 data sheet (640 x 480 px, 10 um pixel pitch, modulation up to 100 MHz)"},
       {"resolution and pixel_pitch_um: the data sheet",
        "field of view: the lens is not part of the sensor; tofsim's default (60 degrees) is kept, set fov_deg "
        "or focal_length_mm for your lens",
        "modulation frequencies (the chip takes up to 100 MHz), frame rate and exposure: set by the system; "
        "tofsim's defaults (20 MHz, 4 phase images, 30 fps, 1 ms) are kept",
        "wavelength: the chip is used at 850 nm and 940 nm; tofsim's default (850 nm) is kept", kLeftRadiometry}});
  return p;
}

// The preset's keys parsed back (for the JSON listing).
toml::table preset_table(const SensorPreset& p) { return toml::parse(p.toml, "preset " + p.name); }

nlohmann::json toml_to_json(const toml::node& n) {
  if (auto a = n.as_array()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& e : *a) j.push_back(toml_to_json(e));
    return j;
  }
  if (auto v = n.as_integer()) return v->get();
  if (auto v = n.as_floating_point()) return v->get();
  if (auto v = n.as_boolean()) return v->get();
  if (auto v = n.as_string()) return v->get();
  return nullptr;
}

}  // namespace

const std::vector<SensorPreset>& sensor_presets() {
  static const std::vector<SensorPreset> presets = make_presets();
  return presets;
}

const SensorPreset* find_sensor_preset(const std::string& name) {
  for (const auto& p : sensor_presets())
    if (p.name == name) return &p;
  return nullptr;
}

std::vector<std::string> sensor_preset_names() {
  std::vector<std::string> names;
  for (const auto& p : sensor_presets()) names.push_back(p.name);
  return names;
}

std::string describe_sensor_presets_text() {
  std::string out;
  for (const auto& p : sensor_presets()) {
    const toml::table t = preset_table(p);
    const auto* res = t["resolution"].as_array();
    out += fmt::format("{}  {}x{}  {}\n", p.name, res->get(0)->value_or<int64_t>(0), res->get(1)->value_or<int64_t>(0),
                       p.camera);
  }
  out +=
      "\nUse one with [sensor] preset = \"NAME\"; keys given in the scene override it. Sources and the meaning of "
      "each value: tofsim presets --markdown (docs/presets.md).\n";
  return out;
}

std::string describe_sensor_presets_json() {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& p : sensor_presets()) {
    const toml::table t = preset_table(p);
    nlohmann::json sensor = nlohmann::json::object();
    for (const auto& [key, value] : t) sensor[std::string(key.str())] = toml_to_json(value);
    list.push_back({{"name", p.name},
                    {"camera", p.camera},
                    {"resolution", sensor["resolution"]},
                    {"source", fmt::format("{}", fmt::join(p.sources, "; "))},
                    {"sources", p.sources},
                    {"sensor", sensor},
                    {"notes", p.notes}});
  }
  return list.dump(2) + "\n";
}

std::string describe_sensor_presets_markdown() {
  std::string out =
      "# Camera presets\n\n"
      "Generated by `tofsim presets --markdown` from the presets' own entries (src/scene/sensor_presets.cpp); do not "
      "edit by hand.\n\n"
      "`[sensor] preset = \"NAME\"` starts the sensor from a real camera; every key the scene gives overrides the "
      "preset's. The optics are one group: a scene that gives any of `fov_deg`, `fx`/`fy`, `focal_length_mm` "
      "replaces all of the preset's optics keys, and a scene that gives `modulation_frequency_hz` replaces the "
      "preset's "
      "`modulation_frequencies_hz` (and the other way round). `[[exposure]]` tables replace the preset's schedule.\n\n"
      "Each value below was transcribed from the public document named with it. Where a document does not give a "
      "value, the preset leaves tofsim's default and says so: a preset is a camera's geometry and schedule, not a "
      "calibrated noise model. Check the values against the document for your device's revision.\n";
  for (const auto& p : sensor_presets()) {
    out += fmt::format("\n## `{}`\n\n{}\n\n```toml\n[sensor]\npreset = \"{}\"  # stands for:\n{}```\n\n", p.name,
                       p.camera, p.name, p.toml);
    out += "Sources:\n\n";
    for (const auto& s : p.sources) out += fmt::format("- {}\n", s);
    out += "\nValues:\n\n";
    for (const auto& n : p.notes) out += fmt::format("- {}\n", n);
  }
  return out;
}

}  // namespace tof
