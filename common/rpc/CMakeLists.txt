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
# --log_level's check (log_level.h), process settings (process_tuning.h),
# and their shared flags, start-up and shutdown (server_flags.h).
add_library(ac_rpc_flags src/auth_flags.cc src/log_level.cc
  src/process_tuning.cc src/server_flags.cc)
target_link_libraries(ac_rpc_flags PUBLIC ac_rpc absl::synchronization
  PRIVATE absl::flags absl::flags_parse absl::flags_usage spdlog::spdlog)
