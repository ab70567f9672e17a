# ac_proto: C++ messages and gRPC stubs of proto/actioncache/v1.
set(AC_PROTO_FILES
  actioncache/v1/tensor.proto
  actioncache/v1/cache_service.proto
  actioncache/v1/policy_service.proto
  grpc/health/v1/health.proto)

get_target_property(AC_GRPC_CPP_PLUGIN gRPC::grpc_cpp_plugin LOCATION)
set(AC_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${AC_PROTO_OUT})

set(AC_PROTO_SRCS)
foreach(proto ${AC_PROTO_FILES})
  get_filename_component(dir ${proto} DIRECTORY)
  get_filename_component(stem ${proto} NAME_WE)
  set(base ${AC_PROTO_OUT}/${dir}/${stem})
  set(outputs ${base}.pb.cc ${base}.pb.h ${base}.grpc.pb.cc ${base}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${AC_PROTO_OUT}
      --grpc_out=${AC_PROTO_OUT}
      --plugin=protoc-gen-grpc=${AC_GRPC_CPP_PLUGIN}
      ${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "protoc ${proto}")
  list(APPEND AC_PROTO_SRCS ${base}.pb.cc ${base}.grpc.pb.cc)
endforeach()

add_library(ac_proto ${AC_PROTO_SRCS})
target_include_directories(ac_proto PUBLIC ${AC_PROTO_OUT})
target_link_libraries(ac_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
# Generated code is not ours to warning-clean.
target_compile_options(ac_proto PRIVATE -w)

# Python messages and stubs for client/python (package actioncache.v1),
# generated here so they never go stale: build/python on PYTHONPATH beside
# client/python.
find_program(AC_GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(AC_GRPC_PYTHON_PLUGIN)
  set(AC_PYTHON_OUT ${PROJECT_BINARY_DIR}/python)
  file(MAKE_DIRECTORY ${AC_PYTHON_OUT})
  set(AC_PYTHON_STUBS)
  foreach(proto actioncache/v1/tensor.proto actioncache/v1/policy_service.proto
                actioncache/v1/cache_service.proto)
    get_filename_component(stem ${proto} NAME_WE)
    set(base ${AC_PYTHON_OUT}/actioncache/v1/${stem})
    add_custom_command(
      OUTPUT ${base}_pb2.py ${base}_pb2_grpc.py
      COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
        --python_out=${AC_PYTHON_OUT} --grpc_python_out=${AC_PYTHON_OUT}
        --plugin=protoc-gen-grpc_python=${AC_GRPC_PYTHON_PLUGIN} ${proto}
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
      WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
      COMMENT "protoc --python_out ${proto}")
    list(APPEND AC_PYTHON_STUBS ${base}_pb2.py ${base}_pb2_grpc.py)
  endforeach()
  add_custom_target(python_stubs ALL DEPENDS ${AC_PYTHON_STUBS})
endif()
