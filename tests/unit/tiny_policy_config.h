// The tiny demo-policy configuration the trainer and corrections tests
// train in seconds.
#ifndef ACTIONCACHE_TESTS_UNIT_TINY_POLICY_CONFIG_H_
#define ACTIONCACHE_TESTS_UNIT_TINY_POLICY_CONFIG_H_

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

}  // namespace actioncache::train

#endif  // ACTIONCACHE_TESTS_UNIT_TINY_POLICY_CONFIG_H_
