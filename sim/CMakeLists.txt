# ac_sim: the simulated SO-101 tabletop (kinematics, tasks, cameras,
# scripted expert), its geometry in Eigen. No gRPC, no LibTorch.
add_library(ac_sim src/so101.cc src/task.cc src/press_button.cc src/pick_place.cc src/drawer.cc src/expert.cc
  src/render.cc src/observation.cc src/demos.cc
  src/expert_corrector.cc)
target_include_directories(ac_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ac_sim PUBLIC ac_common absl::status absl::statusor
  absl::strings absl::span Eigen3::Eigen)

if(ACTIONCACHE_WITH_TORCH)
  add_subdirectory(train)
endif()
if(ACTIONCACHE_BUILD_SERVICES)
  add_subdirectory(fleet)
endif()

add_subdirectory(eval)
add_subdirectory(report)
if(ACTIONCACHE_BUILD_SERVICES AND ACTIONCACHE_WITH_TORCH)
  add_subdirectory(experiment)
endif()
