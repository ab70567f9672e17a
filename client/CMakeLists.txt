# ac_client: C++ clients of the project's services (RemoteCache implements
# cache::Cache over gRPC), a launcher for local server processes, and the
# actioncache_cli tool.
add_library(ac_client src/channel.cc src/remote_cache.cc src/policy_client.cc
  src/server_process.cc src/near_cache.cc src/near_replica.cc
  src/near_follower.cc)
target_include_directories(ac_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ac_client PUBLIC ac_cache ac_cache_proto ac_proto ac_rpc ac_common)

add_executable(actioncache_cli cli_main.cc src/cli_commands.cc src/cache_session.cc
  src/provenance_commands.cc
  src/policy_commands.cc)
target_include_directories(actioncache_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(actioncache_cli PRIVATE ac_client
  absl::flags absl::flags_parse absl::flags_usage absl::flags_usage_internal)
