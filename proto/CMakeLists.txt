# vgm_proto: the vgm.v1 messages and services, one generated library.
set(VGM_PROTOS vgm/v1/rover.proto vgm/v1/testbed.proto vgm/v1/ground.proto
               grpc/health/v1/health.proto)
set(VGM_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${VGM_PROTO_OUT})
set(VGM_PROTO_SRCS)
foreach(proto ${VGM_PROTOS})
  get_filename_component(stem ${proto} NAME_WE)
  get_filename_component(dir ${proto} DIRECTORY)
  set(out ${VGM_PROTO_OUT}/${dir}/${stem})
  add_custom_command(
    OUTPUT ${out}.pb.cc ${out}.pb.h ${out}.grpc.pb.cc ${out}.grpc.pb.h
    COMMAND ${PROTOC} --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${VGM_PROTO_OUT}
            --grpc_out=${VGM_PROTO_OUT} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    COMMENT "protoc ${proto}")
  list(APPEND VGM_PROTO_SRCS ${out}.pb.cc ${out}.grpc.pb.cc)
endforeach()
add_library(vgm_proto ${VGM_PROTO_SRCS})
add_library(vgm::proto ALIAS vgm_proto)
# Generated code is not held to the project's warnings.
target_include_directories(vgm_proto SYSTEM PUBLIC ${VGM_PROTO_OUT})
target_link_libraries(vgm_proto PUBLIC PkgConfig::GRPCPP protobuf::libprotobuf)

# vgm_plan: signing and verifying plans (Ed25519); shared by the ground server and the daemon.
add_library(vgm_plan src/plan_signing.cc)
add_library(vgm::plan ALIAS vgm_plan)
target_include_directories(vgm_plan PUBLIC include)
target_link_libraries(vgm_plan PUBLIC vgm::geometry vgm::proto PRIVATE PkgConfig::SODIUM)
vgm_add_warnings(vgm_plan)

# vgm_rpc: what every gRPC end shares (TLS credentials and peer identities).
add_library(vgm_rpc src/tls.cc src/health.cc)
add_library(vgm::rpc ALIAS vgm_rpc)
target_include_directories(vgm_rpc PUBLIC include)
target_link_libraries(vgm_rpc PUBLIC vgm::geometry vgm::proto PRIVATE vgm::plan)
vgm_add_warnings(vgm_rpc)
