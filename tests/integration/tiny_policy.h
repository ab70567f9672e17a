// A tiny demo policy trained in a few seconds, for integration tests that
// need a real TorchScript policy file behind policy_server.
#ifndef ACTIONCACHE_TESTS_INTEGRATION_TINY_POLICY_H_
#define ACTIONCACHE_TESTS_INTEGRATION_TINY_POLICY_H_

#include <sstream>
#include <string>

#include "absl/status/status.h"
#include "actioncache/train/flow_policy.h"

namespace actioncache::testing {

// Trains on two layouts per task and writes the policy to `path` (and the
// input-keys variant to `inputs_key_out` if set).
inline absl::Status TrainTinyPolicy(const std::string& path,
                                    const std::string& inputs_key_out = "") {
  sim::DemoOptions d;
  d.layouts = 2;
  d.every = 4;
  train::FlowPolicyConfig c;
  c.conv_channels = 8;
  c.cond_dim = 256;  // key_source D = 304: p * D / 2 >= 1 at p = 0.01
  c.head_hidden = 64;
  c.head_layers = 2;
  train::TrainOptions o;
  o.epochs = 2;
  o.batch_size = 16;
  o.inputs_key_out = inputs_key_out;
  std::ostringstream log;
  return train::TrainFlowPolicy(c, sim::CollectDemos(d).samples, o, path, log)
      .status();
}

}  // namespace actioncache::testing

#endif  // ACTIONCACHE_TESTS_INTEGRATION_TINY_POLICY_H_
