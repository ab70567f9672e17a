// The Python test policy (tests/models) behind a policy_server, for
// integration tests: the server's flags and the policy's observation
// (state float32 [4], camera uint8 [8, 8, 3]).
#ifndef ACTIONCACHE_TESTS_INTEGRATION_PYTHON_TEST_POLICY_H_
#define ACTIONCACHE_TESTS_INTEGRATION_PYTHON_TEST_POLICY_H_

#include <string>
#include <vector>

#include "actioncache/v1/policy_service.pb.h"

namespace actioncache::testing {

// `pixels` holds the camera's 192 bytes.
inline v1::Observation PythonPolicyObservation(const std::vector<float>& state,
                                               const std::string& pixels) {
  v1::Observation o;
  o.set_instruction("press the red button");
  v1::Tensor& s = (*o.mutable_tensors())["state"];
  s.set_dtype(v1::DTYPE_FLOAT32);
  s.add_shape(static_cast<int64_t>(state.size()));
  s.set_data(state.data(), state.size() * 4);
  v1::Tensor& c = (*o.mutable_tensors())["camera"];
  c.set_dtype(v1::DTYPE_UINT8);
  c.add_shape(8);
  c.add_shape(8);
  c.add_shape(3);
  c.set_data(pixels);
  return o;
}

// policy_server flags serving `model` (the test policy's file) on cache
// namespace `ns` of `cache`: keys of d = 32, a batch never held back,
// T_hit high enough that only a scene's own entry hits.
inline std::vector<std::string> PythonPolicyServerFlags(
    const std::string& model, const std::string& cache, const std::string& ns,
    const std::string& t_hit = "0.9999") {
  return {"--model=" + model, "--cache=" + cache, "--cache_namespace=" + ns,
          "--key_dim=32", "--density=0.25", "--t_hit=" + t_hit,
          "--max_queue_delay_us=0", "--lookup_timeout_ms=500"};
}

}  // namespace actioncache::testing

#endif  // ACTIONCACHE_TESTS_INTEGRATION_PYTHON_TEST_POLICY_H_
