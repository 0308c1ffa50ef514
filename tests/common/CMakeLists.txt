semexp_test(NAME test_common LIBS yaml-cpp Eigen3::Eigen)
target_include_directories(test_common PRIVATE ${PROJECT_SOURCE_DIR})
