# Shared build settings and helpers for semexp targets.

set(SEMEXP_WARNINGS -Wall -Wextra -Wpedantic -Wno-missing-field-initializers)
# GCC 12's -O2 flow analysis reports false positives inside libstdc++ (std::string and
# std::map copies: GCC bugs 105329, 107138); they are not about our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  list(APPEND SEMEXP_WARNINGS -Wno-restrict -Wno-maybe-uninitialized)
endif()
if(SEMEXP_WERROR)
  list(APPEND SEMEXP_WARNINGS -Werror)
endif()

# Floating point is never contracted (a * b + c fused into one FMA where the target has one):
# the pipeline's outputs are compared bit for bit between runs and between the encoder and the
# decoder of a delta, and must not depend on whether a build enables FMA (-march=native).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-ffp-contract=off)
endif()

if(SEMEXP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# semexp_module(NAME <target> [DEPS ...] [PRIVATE_DEPS ...])
# A module folder is one library target: every .cpp below the folder (CONFIGURE_DEPENDS, so a
# new file is picked up by the next build), included from the repository root.
function(semexp_module)
  cmake_parse_arguments(M "" "NAME" "DEPS;PRIVATE_DEPS;EXCLUDE" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  foreach(ex IN LISTS M_EXCLUDE)
    list(FILTER srcs EXCLUDE REGEX "${ex}")
  endforeach()
  if(srcs)
    add_library(${M_NAME} STATIC ${srcs})
    target_include_directories(${M_NAME} PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
    target_compile_options(${M_NAME} PRIVATE ${SEMEXP_WARNINGS})
    target_link_libraries(${M_NAME} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  else()
    add_library(${M_NAME} INTERFACE)
    target_include_directories(${M_NAME} INTERFACE ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
    target_link_libraries(${M_NAME} INTERFACE ${M_DEPS})
  endif()
endfunction()

# semexp_test(NAME <exe> [LIBS ...]): one GoogleTest executable of every .cpp in the current
# folder, registered with CTest. Tests run from the repository root, so fixtures are found as
# data/... and tests/data/...
function(semexp_test)
  cmake_parse_arguments(T "" "NAME" "LIBS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(${T_NAME} ${srcs})
  target_compile_options(${T_NAME} PRIVATE ${SEMEXP_WARNINGS})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  # Absolute: tests hand these paths to other programs (node, chromium, CloudCompare) that do
  # not run in the repository root.
  target_compile_definitions(${T_NAME} PRIVATE SEMEXP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               SEMEXP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${T_NAME} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endfunction()
