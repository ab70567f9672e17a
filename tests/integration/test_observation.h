// The observation of the Python test policy (tests/models), for tests
// that call a policy_server serving it: state float32 [4], camera uint8
// [8, 8, 3].
#ifndef ACTIONCACHE_TESTS_INTEGRATION_TEST_OBSERVATION_H_
#define ACTIONCACHE_TESTS_INTEGRATION_TEST_OBSERVATION_H_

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

}  // namespace actioncache::testing

#endif  // ACTIONCACHE_TESTS_INTEGRATION_TEST_OBSERVATION_H_
