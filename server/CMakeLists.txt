# The policy server: the engine (no gRPC, buildable on its own against any
# LibTorch), the PolicyService edge, and the policy_server binary.
add_subdirectory(engine)
if(ACTIONCACHE_BUILD_SERVICES)
  add_subdirectory(grpc)
  if(ACTIONCACHE_WITH_TORCH)
    add_executable(policy_server main.cc)
    target_link_libraries(policy_server PRIVATE ac_policy_grpc ac_engine_torch
      ac_client ac_rpc ac_rpc_flags absl::flags absl::flags_parse absl::flags_usage
      absl::flags_usage_internal spdlog::spdlog)
  endif()
endif()
