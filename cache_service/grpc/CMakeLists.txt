# ac_cache_grpc: actioncache.v1.CacheService served over the cache library.
add_library(ac_cache_grpc src/cache_service_impl.cc src/watch_reactor.cc
  src/cache_metrics.cc)
target_include_directories(ac_cache_grpc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ac_cache_grpc PUBLIC ac_cache ac_cache_proto ac_proto ac_rpc ac_common
  ac_metrics)
