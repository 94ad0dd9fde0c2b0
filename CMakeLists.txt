cmake_minimum_required(VERSION 3.20)
project(semfuse VERSION 0.1.0 LANGUAGES CXX)

# Module dependency direction (no upward includes; src/ is the include root; docs/architecture.md):
#   core     <- io, fusion, mesh, sim, eval, viz, nn
#   nn       <- core only (+ LibTorch, privately: the only module that sees it)
#   pipeline <- every module but nn: dataset -> fusion -> result files, for the verbs
#   learned  <- pipeline and nn: the jobs that run a model (reconstruct, training data)
#   apps/semfuse <- pipeline, learned (and the modules whose types its verbs name).
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  # -march=native: the hot loops (fusion, marching cubes) are auto-vectorised; this is a
  # source build for the machine it runs on. Override with -DSEMFUSE_NATIVE=OFF for packaging.
  option(SEMFUSE_NATIVE "Optimise for the build machine's CPU" ON)
  if(SEMFUSE_NATIVE)
    add_compile_options(-march=native)
  endif()
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # Eigen with AVX-512 trips GCC 12's maybe-uninitialized analysis (false positives).
  add_compile_options(-Wno-maybe-uninitialized)
endif()

option(SEMFUSE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SEMFUSE_BUILD_BENCH "Build the benchmarks (needs Open3D)" ON)
option(SEMFUSE_BUILD_PYTHON "Build the Python module (needs pybind11-dev, python3-dev, python3-numpy)" ON)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
pkg_check_modules(LIBISAL REQUIRED IMPORTED_TARGET libisal)
# LibTorch (Debian libtorch-dev); only src/nn, tests/nn and bench_nn include it (checked by the
# ctest `layering`, tests/layering_test.sh).
find_package(Torch REQUIRED)

# One module = one folder = one target (semfuse::<module> when installed). Sources are globbed
# per folder so that adding a file needs no CMake edit; internal/ holds private helpers. Modules
# are shared libraries, so that their private dependencies (LibTorch behind nn, OpenCV, Embree,
# libzip) stay private to them for programs built against the installed package.
include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(semfuse_modules "")
function(semfuse_module name)
  cmake_parse_arguments(M "" "" "PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX "/src/${name}/plugin/")  # loaded at run time, built on their own
  add_library(semfuse_${name} SHARED ${srcs})
  add_library(semfuse::${name} ALIAS semfuse_${name})
  set_target_properties(semfuse_${name} PROPERTIES EXPORT_NAME ${name} VERSION ${PROJECT_VERSION}
                        SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  target_include_directories(semfuse_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/semfuse>)
  target_link_libraries(semfuse_${name} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  set(semfuse_modules ${semfuse_modules} semfuse_${name} PARENT_SCOPE)
endfunction()

semfuse_module(core PUBLIC_DEPS Eigen3::Eigen OpenMP::OpenMP_CXX)
semfuse_module(io PUBLIC_DEPS semfuse_core nlohmann_json::nlohmann_json
               PRIVATE_DEPS opencv_core opencv_imgproc PkgConfig::LIBZIP PkgConfig::LIBDEFLATE PkgConfig::LIBISAL
                            ZLIB::ZLIB tinyobjloader::tinyobjloader ${CMAKE_DL_LIBS})
# OpenCV's image codecs, which io loads on first use (src/io/internal/opencv_codecs.h): beside the
# libraries in the build tree and installed.
add_library(semfuse_opencv_codecs MODULE src/io/plugin/opencv_codecs.cpp)
target_include_directories(semfuse_opencv_codecs PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(semfuse_opencv_codecs PRIVATE opencv_core opencv_imgcodecs)
set_target_properties(semfuse_opencv_codecs PROPERTIES CXX_VISIBILITY_PRESET hidden)
add_dependencies(semfuse_io semfuse_opencv_codecs)
semfuse_module(fusion PUBLIC_DEPS semfuse_core)
semfuse_module(mesh PUBLIC_DEPS semfuse_core)
semfuse_module(sim PUBLIC_DEPS semfuse_core PRIVATE_DEPS embree opencv_core opencv_imgproc opencv_calib3d)
semfuse_module(eval PUBLIC_DEPS semfuse_core)
semfuse_module(viz PUBLIC_DEPS semfuse_core)
semfuse_module(nn PUBLIC_DEPS semfuse_core nlohmann_json::nlohmann_json
               PRIVATE_DEPS ${TORCH_LIBRARIES})
semfuse_module(pipeline PUBLIC_DEPS semfuse_core semfuse_io semfuse_fusion semfuse_mesh semfuse_sim
               semfuse_eval semfuse_viz)
# The jobs that run a network: apart from pipeline, so that the verbs without one never load
# LibTorch (its loading was most of their start-up).
semfuse_module(learned PUBLIC_DEPS semfuse_pipeline semfuse_nn)
# Every result records the version that wrote it.
target_compile_definitions(semfuse_pipeline PRIVATE SEMFUSE_VERSION="${PROJECT_VERSION}")
target_compile_definitions(semfuse_learned PRIVATE SEMFUSE_VERSION="${PROJECT_VERSION}")
# The fused primal-dual kernels' square roots vectorise only without errno (their arguments are
# ≥ 1, so errno could never be set).
set_source_files_properties(src/nn/internal/fused_primal_dual.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)

add_subdirectory(apps/semfuse)

# The installed package: libraries, headers (under include/semfuse, the include root of src/),
# semfuseConfig.cmake with the exported targets semfuse::core … semfuse::pipeline, semfuse.pc.
include(CMakePackageConfigHelpers)
install(TARGETS ${semfuse_modules} EXPORT semfuseTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS semfuse_opencv_codecs LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS semfuse RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS semfuse-cli semfuse-cli-torchfree RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/semfuse)
install(DIRECTORY src/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/semfuse FILES_MATCHING PATTERN "*.h")
set(semfuse_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/semfuse)
install(EXPORT semfuseTargets NAMESPACE semfuse:: DESTINATION ${semfuse_cmake_dir})
configure_package_config_file(cmake/semfuseConfig.cmake.in ${CMAKE_BINARY_DIR}/semfuseConfig.cmake
                              INSTALL_DESTINATION ${semfuse_cmake_dir})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/semfuseConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/semfuseConfig.cmake ${CMAKE_BINARY_DIR}/semfuseConfigVersion.cmake
        DESTINATION ${semfuse_cmake_dir})
configure_file(cmake/semfuse.pc.in ${CMAKE_BINARY_DIR}/semfuse.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/semfuse.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

if(SEMFUSE_BUILD_PYTHON)
  # Debian's interpreter, not whichever `python3` comes first on PATH (a virtualenv or pyenv
  # without NumPy): the module is built for, and tested with, the system's Python.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  add_subdirectory(python)
endif()

if(SEMFUSE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SEMFUSE_BUILD_BENCH AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
