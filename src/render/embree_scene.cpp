// The path tracer for Embree's posed scenes: its one instantiation in this backend.
#include "embree_scene.h"

#include "path_tracer_impl.h"

namespace tof {

template class PathTracer<EmbreePosedScene>;

}  // namespace tof
