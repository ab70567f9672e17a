// The tiny demo-policy configuration the trainer and corrections tests
// train in seconds.
#ifndef ACTIONCACHE_TESTS_UNIT_TINY_POLICY_CONFIG_H_
#define ACTIONCACHE_TESTS_UNIT_TINY_POLICY_CONFIG_H_

#include <vector>

#include "actioncache/sim/demos.h"
#include "actioncache/train/flow_policy.h"

namespace actioncache::train {

inline FlowPolicyConfig TinyPolicyConfig() {
  FlowPolicyConfig c;
  c.conv_channels = 8;
  c.cond_dim = 32;
  c.head_hidden = 64;
  c.head_layers = 2;
  return c;
}

// The expert's demonstrations on 2 layouts per task, one step in 3.
inline std::vector<sim::DemoSample> TinyDemos() {
  sim::DemoOptions d;
  d.layouts = 2;
  d.every = 3;
  return sim::CollectDemos(d).samples;
}

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TESTS_UNIT_TINY_POLICY_CONFIG_H_
