// The expression stage: a per-pixel formula over channels and parameters, straight from the
// scene file (muParser, evaluated in bulk over the whole frame).
#include <muParser.h>

#include <atomic>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "stages.h"
#include "tof/core/error.h"

namespace tof {
namespace {

double* remember_name(const char* name, void* user) {
  static thread_local double dummy;
  static_cast<std::vector<std::string>*>(user)->push_back(name);
  return &dummy;
}

class Expression final : public PixelStage {
 public:
  explicit Expression(const StageParams& p) : params_(p) {
    // Parse once up front, so that a syntax error is reported before the first ray.
    try {
      mu::Parser parser;
      define_constants(parser);
      parser.SetVarFactory(remember_name, &variables_);
      parser.SetExpr(p.text("expression"));
      parser.GetUsedVar();
    } catch (const mu::Parser::exception_type& e) {
      throw InputError(p.loc, fmt::format("expression \"{}\": {}", p.text("expression"), e.GetMsg()));
    }
  }

  void check_inputs(const ChannelLookup& channels) const override {
    for (const std::string& name : variables_)
      if (channels(name) != 1) throw unknown(name);
  }

  void run(const StageContext& ctx, Frame& frame) const override {
    const size_t n = size_t(ctx.width) * ctx.height;
    std::vector<std::vector<double>> inputs;
    mu::Parser parser;
    define_constants(parser);
    for (const std::string& name : variables_) {
      auto it = frame.channels.find(name);
      if (it == frame.channels.end() || it->second.components != 1) throw unknown(name);
      const Channel& c = it->second;
      std::vector<double> values(n);
      for (size_t p = 0; p < n; ++p)
        values[p] = c.dtype == DType::f32   ? c.data<float>()[p]
                    : c.dtype == DType::i32 ? c.data<int32_t>()[p]
                                            : c.data<uint8_t>()[p];
      inputs.push_back(std::move(values));
      parser.DefineVar(name, inputs.back().data());
    }
    std::vector<double> result(n);
    try {
      parser.SetExpr(params_.text("expression"));
      parser.Eval(result.data(), int(n));
    } catch (const mu::Parser::exception_type& e) {
      throw InputError(params_.loc, fmt::format("expression \"{}\": {}", params_.text("expression"), e.GetMsg()));
    }
    // inf and NaN (a division by zero, a log of 0) are no measurement: 0, and not valid.
    uint8_t* valid = nullptr;
    if (auto v = frame.channels.find(channel::valid.name); v != frame.channels.end() && v->second.dtype == DType::u8)
      valid = v->second.data<uint8_t>();
    size_t not_finite = 0;
    for (size_t p = 0; p < n; ++p)
      if (!std::isfinite(result[p])) {
        result[p] = 0;
        if (valid) valid[p] = 0;
        ++not_finite;
      }
    if (not_finite) {
      if (!warned_.exchange(true))
        spdlog::warn(
            "{}: expression \"{}\" gave inf or NaN at {} pixel(s) of frame {}; they are stored as 0 and marked "
            "not valid (said once)",
            params_.loc.str(), params_.text("expression"), not_finite, frame.index);
    }
    const std::string& output = params_.text("output");
    auto existing = frame.channels.find(output);
    if (existing != frame.channels.end() && existing->second.dtype == DType::u8) {
      uint8_t* out = existing->second.data<uint8_t>();
      for (size_t p = 0; p < n; ++p) out[p] = result[p] != 0 ? 1 : 0;  // masks stay masks
      return;
    }
    float* out = frame.add(output, DType::f32, ctx.width, ctx.height).data<float>();
    for (size_t p = 0; p < n; ++p) out[p] = float(result[p]);
  }

 private:
  InputError unknown(const std::string& name) const {
    return InputError(params_.loc, fmt::format("expression \"{}\": '{}' is neither a parameter nor a one-component "
                                               "channel of this frame",
                                               params_.text("expression"), name));
  }
  void define_constants(mu::Parser& parser) const {
    for (const auto& [name, value] : params_.values) parser.DefineConst(name, value);
  }
  StageParams params_;
  std::vector<std::string> variables_;
  mutable std::atomic<bool> warned_{false};
};

}  // namespace

void register_expression(StageRegistry& r) {
  StageInfo info{
      .name = "expression",
      .kind = StageKind::pixel,
      .summary =
          "Sets a channel per pixel from a formula over channels and parameters (muParser syntax: + - * / ^, "
          "sin, cos, sqrt, exp, log, abs, min, max, a ? b : c, ...). Channels are read by name (distance, "
          "amplitude, gt_distance, phase_0, ...); numbers of the stage's own table and of [parameters] are "
          "constants. The output is float32, or stays a 0/1 mask when it is one (valid).",
      .parameters = {},
      .reads = {},
      .writes = {},
      .example =
          "[[pipeline]]\nstage = \"expression\"\noutput = \"distance\"\nexpression = \"distance + bias_m\"\nbias_m "
          "= 0.01"};
  info.text_parameters = {{"output", "the channel to write"}, {"expression", "the formula"}};
  info.takes_any_number = true;
  info.writes_of = [](const StageParams& p) { return std::vector<std::string>{p.text("output")}; };
  r.add(std::move(info),
        StageRegistry::PixelFactory([](const StageParams& p) { return std::make_unique<Expression>(p); }));
}

}  // namespace tof
