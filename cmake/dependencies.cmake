# Every dependency is a Debian 12 package (scripts/install-deps.sh installs them by name).

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(Protobuf REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(embree 3.13 REQUIRED)
find_package(assimp REQUIRED)
find_package(octomap REQUIRED)
find_package(GTest REQUIRED)
include(GoogleTest)
find_package(benchmark REQUIRED)

# OpenCV: Debian's split -dev packages ship no CMake config, so find the three libraries we use.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(comp core imgproc imgcodecs)
  find_library(OPENCV_${comp}_LIB opencv_${comp} REQUIRED)
endforeach()
add_library(semexp_opencv INTERFACE)
target_include_directories(semexp_opencv SYSTEM INTERFACE ${OPENCV_INCLUDE_DIR})
target_link_libraries(semexp_opencv INTERFACE ${OPENCV_core_LIB} ${OPENCV_imgproc_LIB}
                                              ${OPENCV_imgcodecs_LIB})
add_library(semexp::opencv ALIAS semexp_opencv)

# OMPL 1.5 on Debian has no imported target and needs Boost.Filesystem to link.
find_path(OMPL_INCLUDE_DIR ompl/base/SpaceInformation.h PATH_SUFFIXES ompl-1.5 REQUIRED)
find_library(OMPL_LIB ompl REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem system serialization)
add_library(semexp_ompl INTERFACE)
target_include_directories(semexp_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIR})
target_link_libraries(semexp_ompl INTERFACE ${OMPL_LIB} Boost::filesystem Boost::system
                                            Boost::serialization)
add_library(semexp::ompl ALIAS semexp_ompl)

add_library(semexp_octomap INTERFACE)
target_include_directories(semexp_octomap SYSTEM INTERFACE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(semexp_octomap INTERFACE ${OCTOMAP_LIBRARIES})
add_library(semexp::octomap ALIAS semexp_octomap)

# CGAL adds -frounding-math; it is linked only by the metrics translation units that need it.
find_package(CGAL REQUIRED)
