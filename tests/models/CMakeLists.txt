# Test models: one written in Python and saved with torch.jit.save (needs
# Debian's python3-torch), one built in C++ with torch::jit::Module.
find_program(AC_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(AC_TEST_MODELS ${CMAKE_CURRENT_BINARY_DIR})
# The Python writers set the contract's attributes through this helper.
set(AC_CONTRACT_PY ${PROJECT_SOURCE_DIR}/client/python/actioncache/contract.py)

add_executable(make_cpp_policy make_cpp_policy.cc)
target_link_libraries(make_cpp_policy PRIVATE ac_engine_torch ${TORCH_LIBRARIES})
target_include_directories(make_cpp_policy PRIVATE ${TORCH_INCLUDE_DIRS})

# The Python test policy, and the C++ one's twin (its contract set by the
# Python helper).
foreach(model python_policy contract_twin)
  add_custom_command(
    OUTPUT ${AC_TEST_MODELS}/${model}.pt
    COMMAND ${AC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_${model}.py
            ${AC_TEST_MODELS}/${model}.pt
    DEPENDS make_${model}.py ${AC_CONTRACT_PY}
    COMMENT "torch.jit.save ${model}.pt")
endforeach()
add_custom_command(
  OUTPUT ${AC_TEST_MODELS}/cpp_policy.pt
  COMMAND make_cpp_policy ${AC_TEST_MODELS}/cpp_policy.pt
  DEPENDS make_cpp_policy
  COMMENT "torch::jit::Module::save cpp_policy.pt")
add_custom_command(
  OUTPUT ${AC_TEST_MODELS}/cpp_policy_retrained.pt
  COMMAND make_cpp_policy ${AC_TEST_MODELS}/cpp_policy_retrained.pt 2.001
  DEPENDS make_cpp_policy
  COMMENT "torch::jit::Module::save cpp_policy_retrained.pt")
set(AC_TOKEN_MODEL_FILES)
find_program(AC_SPM_TRAIN spm_train)
if(SENTENCEPIECE_FOUND AND AC_SPM_TRAIN)
  # A tiny SentencePiece model trained here by spm_train, and a policy
  # that reads token ids (tests of the server's tokenization).
  set(AC_TOKEN_MODEL_FILES ${AC_TEST_MODELS}/token_policy.pt
      ${AC_TEST_MODELS}/token_policy.spm.model
      ${AC_TEST_MODELS}/token_policy_expected.tsv
      ${AC_TEST_MODELS}/template_policy.pt
      ${AC_TEST_MODELS}/template_policy_expected.tsv)
  add_custom_command(
    OUTPUT ${AC_TOKEN_MODEL_FILES}
    COMMAND ${AC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_token_policy.py
            ${AC_TEST_MODELS}
    DEPENDS make_token_policy.py ${AC_CONTRACT_PY}
    COMMENT "spm_train + torch.jit.save token_policy.pt")
  # The pi0-shaped reference VLA (models/reference_vla), exported through
  # client/python/actioncache/export.py: pi0 with the state in its key,
  # pi0.5 integrating 0 -> 1, and pi0 whose key ignores the state.
  set(AC_VLA_DIR ${PROJECT_SOURCE_DIR}/models/reference_vla)
  set(AC_VLA_SOURCES ${AC_VLA_DIR}/export_reference_vla.py
      ${AC_VLA_DIR}/pi0_reference.py ${AC_VLA_DIR}/stages.py
      ${PROJECT_SOURCE_DIR}/client/python/actioncache/export.py
      ${AC_CONTRACT_PY})
  foreach(vla "reference_vla" "reference_vla_pi05" "reference_vla_nostate")
    set(args)
    if(vla STREQUAL "reference_vla_pi05")
      set(args --variant=pi05 --time_convention=noise_at_0)
    elseif(vla STREQUAL "reference_vla_nostate")
      set(args --no_state_in_key)
    endif()
    set(files ${AC_TEST_MODELS}/${vla}.pt ${AC_TEST_MODELS}/${vla}.spm.model
        ${AC_TEST_MODELS}/${vla}_check.tsv
        ${AC_TEST_MODELS}/${vla}_package_metadata.tsv)
    add_custom_command(
      OUTPUT ${files}
      COMMAND ${AC_SYSTEM_PYTHON} ${AC_VLA_DIR}/export_reference_vla.py
              ${AC_TEST_MODELS} --name=${vla} ${args}
      DEPENDS ${AC_VLA_SOURCES}
      COMMENT "export ${vla}.pt")
    list(APPEND AC_TOKEN_MODEL_FILES ${files})
  endforeach()
endif()
add_custom_command(
  OUTPUT ${AC_TEST_MODELS}/state_key_liar.pt ${AC_TEST_MODELS}/kv_without_mask.pt
         ${AC_TEST_MODELS}/scaled_actions.pt ${AC_TEST_MODELS}/bad_action_map.pt
  COMMAND ${AC_SYSTEM_PYTHON}
          ${CMAKE_CURRENT_SOURCE_DIR}/make_contract_check_policies.py
          ${AC_TEST_MODELS}
  DEPENDS make_contract_check_policies.py ${AC_CONTRACT_PY}
  COMMENT "torch.jit.save the contract-check policies")
add_custom_target(test_models ALL DEPENDS
  ${AC_TEST_MODELS}/python_policy.pt ${AC_TEST_MODELS}/cpp_policy.pt
  ${AC_TEST_MODELS}/contract_twin.pt ${AC_TEST_MODELS}/cpp_policy_retrained.pt ${AC_TOKEN_MODEL_FILES}
  ${AC_TEST_MODELS}/state_key_liar.pt ${AC_TEST_MODELS}/kv_without_mask.pt
  ${AC_TEST_MODELS}/scaled_actions.pt ${AC_TEST_MODELS}/bad_action_map.pt)
set(AC_TEST_MODELS ${AC_TEST_MODELS} PARENT_SCOPE)
