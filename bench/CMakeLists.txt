# Benchmarks: built by default, never part of ctest. Run them with scripts/bench.sh.
# Open3D is the peer for TSDF integration; it is linked by this benchmark only.
find_package(Open3D QUIET)
if(Open3D_FOUND)
  add_executable(bench_tsdf_integration tsdf_integration_bench.cpp)
  target_link_libraries(bench_tsdf_integration PRIVATE semfuse_core semfuse_io semfuse_fusion Open3D::Open3D)
  add_executable(bench_surface_accuracy surface_accuracy_bench.cpp)
  target_link_libraries(bench_surface_accuracy PRIVATE semfuse_core semfuse_io semfuse_fusion semfuse_pipeline Open3D::Open3D)
  add_executable(bench_open3d_fuse_peer open3d_fuse_peer.cpp)
  target_link_libraries(bench_open3d_fuse_peer PRIVATE Open3D::Open3D nlohmann_json::nlohmann_json)
else()
  message(STATUS "Open3D not found: bench_tsdf_integration (TSDF peer benchmark) is not built")
endif()

add_executable(bench_simulate simulate_bench.cpp)
target_link_libraries(bench_simulate PRIVATE semfuse_core semfuse_io semfuse_sim)

# The reconstruction network: a training step, whole-scene inference and the tile-margin curve,
# each against a conv3d floor measured in the same run. Includes src/nn/internal (LibTorch).
add_executable(bench_nn nn_bench.cpp)
target_link_libraries(bench_nn PRIVATE semfuse_pipeline semfuse_nn ${TORCH_LIBRARIES})

# The C++ side of the Python module's overhead (bench/python_overhead.sh).
add_executable(bench_fuse_dataset fuse_dataset_bench.cpp)
target_link_libraries(bench_fuse_dataset PRIVATE semfuse_core semfuse_io semfuse_fusion)
