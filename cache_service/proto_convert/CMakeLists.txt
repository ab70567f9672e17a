# ac_cache_proto: conversions between cache_service.proto's messages and
# the cache library's types, for the service (ac_cache_grpc) and its
# clients (ac_client). No gRPC service code.
add_library(ac_cache_proto src/proto_convert.cc src/replica_convert.cc)
target_include_directories(ac_cache_proto
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ac_cache_proto PUBLIC ac_cache_api ac_proto absl::status
  absl::statusor absl::strings PRIVATE ac_rpc ac_common)
