// Pointwise stages, alone and fused: a block of rows goes through every stage of a run of
// consecutive pointwise stages before the next block starts (include/tof/sensor/stage.h).
#include <algorithm>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "tof/sensor/pipeline.h"
#include "tof/sensor/stage.h"

namespace tof {
namespace {

// Rows per block: about 4096 pixels, so that a block's taps and outputs (some 100 bytes a
// pixel with four phase images) stay in a core's second-level cache between stages.
int rows_per_block(int width) { return std::max(1, 4096 / std::max(1, width)); }

void run_rows(const std::vector<RowWork>& works, int height, int width) {
  tbb::parallel_for(tbb::blocked_range<int>(0, height, rows_per_block(width)), [&](const tbb::blocked_range<int>& r) {
    for (const RowWork& work : works) work(r.begin(), r.end());
  });
}

}  // namespace

void PointwiseStage::run(const StageContext& context, Frame& frame) const {
  const RowWork work = prepare(context, frame);
  if (work) run_rows({work}, context.height, context.width);
}

void run_pixel_stages(const std::vector<std::unique_ptr<PixelStage>>& stages, const StageContext& context,
                      Frame& frame) {
  std::vector<RowWork> fused;
  auto flush = [&] {
    if (!fused.empty()) run_rows(fused, context.height, context.width);
    fused.clear();
  };
  for (const auto& stage : stages) {
    if (const auto* pointwise = dynamic_cast<const PointwiseStage*>(stage.get())) {
      if (RowWork work = pointwise->prepare(context, frame)) fused.push_back(std::move(work));
      continue;
    }
    flush();
    stage->run(context, frame);
  }
  flush();
}

}  // namespace tof
