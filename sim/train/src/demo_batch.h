// Demonstrations as the demo policy's tensors (internal): the inputs of
// its features() method and the expert's chunks. For the trainer's .cc
// files, which include LibTorch; this header declares its types only.
#ifndef ACTIONCACHE_TRAIN_SRC_DEMO_BATCH_H_
#define ACTIONCACHE_TRAIN_SRC_DEMO_BATCH_H_

#include <cstddef>
#include <string>
#include <vector>

#include "actioncache/sim/demos.h"

namespace at {
class Tensor;
}  // namespace at
namespace c10 {
struct IValue;
}  // namespace c10

namespace actioncache::train {

// features()' inputs for demos[idx[0]], demos[idx[1]], ...: the overhead
// and wrist images (uint8 [B, S, S, 3]), the joint state [B, J] and the
// bag of instruction words over `vocab` [B, V].
std::vector<c10::IValue> FeatureInputs(
    const std::vector<sim::DemoSample>& demos, const std::vector<size_t>& idx,
    const std::vector<std::string>& vocab, int image_size);

// The expert's chunks of the same samples, [B, H, J].
at::Tensor Chunks(const std::vector<sim::DemoSample>& demos,
                  const std::vector<size_t>& idx, int horizon);

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TRAIN_SRC_DEMO_BATCH_H_
