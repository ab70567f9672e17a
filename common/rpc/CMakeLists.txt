# ac_rpc: what every gRPC edge shares: absl <-> grpc status conversion,
# tensor codec, server start-up (health, reflection, limits) and drain.
add_library(ac_rpc src/status.cc src/tensor_codec.cc src/server_runner.cc
  src/auth.cc src/rpc_metrics.cc)
target_include_directories(ac_rpc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ac_rpc
  PUBLIC ac_proto ac_common ac_metrics gRPC::grpc++ absl::status absl::statusor
         absl::strings absl::time absl::span absl::flat_hash_map
  PRIVATE gRPC::grpc++_reflection)

# ac_rpc_flags: the servers' authentication flags (auth_flags.h),
# --log_level's check (log_level.h) and process settings
# (process_tuning.h).
add_library(ac_rpc_flags src/auth_flags.cc src/log_level.cc
  src/process_tuning.cc)
target_link_libraries(ac_rpc_flags PUBLIC ac_rpc
  PRIVATE absl::flags absl::synchronization spdlog::spdlog)
