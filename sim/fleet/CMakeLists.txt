# ac_fleet: simulated robots calling policy_server over gRPC; fleet binary.
add_library(ac_fleet src/fleet.cc)
target_include_directories(ac_fleet PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Its public header is plain C++: the proto and the client stay private.
target_link_libraries(ac_fleet PUBLIC ac_sim absl::statusor
  PRIVATE ac_client ac_proto)

add_executable(fleet fleet_main.cc)
target_link_libraries(fleet PRIVATE ac_fleet absl::flags absl::flags_parse
  absl::flags_usage absl::strings absl::str_format)
