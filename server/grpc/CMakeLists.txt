# ac_policy_grpc: actioncache.v1.PolicyService over the engine.
find_package(JPEG REQUIRED)
add_library(ac_policy_grpc src/policy_service_impl.cc
  src/observation_codec.cc src/jpeg.cc src/predict_metrics.cc
  src/near_cache_metrics.cc)
target_include_directories(ac_policy_grpc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ac_policy_grpc PUBLIC ac_engine ac_client ac_proto ac_rpc
  ac_common ac_metrics PRIVATE JPEG::JPEG)
