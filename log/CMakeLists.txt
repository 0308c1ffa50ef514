# log/: the MCAP container (log/mcap/), the message schemas (log/schemas/), semexp's channels.
semexp_module(NAME semexp_log
  DEPS Threads::Threads
  PRIVATE_DEPS PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB)

# semexp's message schemas (log/schemas/**/*.proto): C++ generated into the build tree by
# Debian's protoc, imported as "foxglove/RawImage.pb.h" / "semexp/segmentation.pb.h". One protoc
# call over all files with log/schemas as the only import root, so each file's name in the
# descriptors (and so in the FileDescriptorSets stored in logs) is "foxglove/X.proto".
file(GLOB_RECURSE semexp_log_protos CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/schemas
  ${CMAKE_CURRENT_SOURCE_DIR}/schemas/*.proto)
list(SORT semexp_log_protos)
set(semexp_log_proto_out ${PROJECT_BINARY_DIR}/log/schemas)
set(semexp_log_proto_srcs)
set(semexp_log_proto_deps)
foreach(proto IN LISTS semexp_log_protos)
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  list(APPEND semexp_log_proto_srcs ${semexp_log_proto_out}/${stem}.pb.cc
    ${semexp_log_proto_out}/${stem}.pb.h)
  list(APPEND semexp_log_proto_deps ${CMAKE_CURRENT_SOURCE_DIR}/schemas/${proto})
endforeach()
add_custom_command(
  OUTPUT ${semexp_log_proto_srcs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${semexp_log_proto_out}
  COMMAND protobuf::protoc --cpp_out=${semexp_log_proto_out} -I ${CMAKE_CURRENT_SOURCE_DIR}/schemas
    ${semexp_log_protos}
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/schemas
  DEPENDS ${semexp_log_proto_deps} protobuf::protoc
  COMMENT "protoc: semexp log schemas"
  VERBATIM)
# Generated code is not ours to warn about.
set_source_files_properties(${semexp_log_proto_srcs} PROPERTIES GENERATED TRUE COMPILE_OPTIONS -w)
target_sources(semexp_log PRIVATE ${semexp_log_proto_srcs})
target_include_directories(semexp_log PUBLIC ${semexp_log_proto_out})
target_link_libraries(semexp_log PUBLIC protobuf::libprotobuf PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(semexp_log PRIVATE SEMEXP_LOG_WRITER_VERSION="${PROJECT_VERSION}"
  SEMEXP_LOG_BUILD_TYPE="${CMAKE_BUILD_TYPE}")

# The fuzz build instruments the library itself, so libFuzzer sees coverage inside the readers
# and the sanitizers check them (fuzz/ links the fuzzer runtime).
if(SEMEXP_FUZZ)
  target_compile_options(semexp_log PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
endif()
