# ac_rpc: what every gRPC edge shares: absl <-> grpc status conversion,
# tensor codec, server start-up (health, reflection, limits) and drain.
add_library(ac_rpc src/status.cc src/tensor_codec.cc src/server_runner.cc)
target_include_directories(ac_rpc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ac_rpc
  PUBLIC ac_proto ac_common gRPC::grpc++ absl::status absl::statusor
         absl::strings absl::time absl::span
  PRIVATE gRPC::grpc++_reflection)
