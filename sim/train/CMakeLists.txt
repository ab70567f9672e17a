# ac_trainer: trains the demo flow policy on expert demonstrations with
# LibTorch and saves it as TorchScript; train_policy is its command line.
# By job: the TorchScript source (policy_script), the module
# (policy_model), training (training, demo_batch, warm_start), re-keying
# (rekey) and the encoder's fixed terms (encoder_terms). The model
# contract's attributes come from the TorchScript backend (model_contract.h).
add_library(ac_trainer src/policy_script.cc src/policy_model.cc
  src/demo_batch.cc src/warm_start.cc src/training.cc src/rekey.cc
  src/encoder_terms.cc)
target_include_directories(ac_trainer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${TORCH_INCLUDE_DIRS})
target_link_libraries(ac_trainer PUBLIC ac_sim absl::status absl::statusor
  PRIVATE ac_engine_torch ${TORCH_LIBRARIES} absl::strings absl::str_format)

# ac_corrections: a trained policy runs the tasks in process through the
# engine and the expert labels what it visits (DAgger), or draws chunks
# between the expert's modes. No LibTorch headers.
add_library(ac_corrections src/corrections.cc src/between_modes.cc
  src/sampling.cc)
target_include_directories(ac_corrections PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(ac_corrections PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ac_corrections PUBLIC ac_sim ac_engine PRIVATE absl::strings)

add_executable(train_policy train_main.cc)
target_link_libraries(train_policy PRIVATE ac_trainer ac_corrections
  ac_engine_torch absl::flags absl::flags_parse absl::flags_usage absl::strings
  absl::time)

add_executable(between_modes between_modes_main.cc)
target_link_libraries(between_modes PRIVATE ac_corrections ac_engine_torch
  absl::flags absl::flags_parse absl::flags_usage absl::strings)
