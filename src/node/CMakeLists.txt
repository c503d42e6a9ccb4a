# node: the MPI-free node engine — frame states, the refinement clock, the tile loader thread,
# the node renderer (a node's tiles, their progressively refined textures and the fallback),
# camera paths, the frame transports' interface and the local one, the tile assignment and the
# render front-end (RenderLoop) over any transport. One process and every MPI rank run it.
voxwall_module(NAME node DEPENDS core wall store view render
  PRIVATE_DEPENDS render_gl render_cpu display
  LIBS nlohmann_json::nlohmann_json)

# voxwall_channels_bench: render time per channel count, CPU and GL (docs/BENCHMARKS.md).
add_executable(voxwall_channels_bench bench/ChannelsRenderBench.cpp)
target_link_libraries(voxwall_channels_bench PRIVATE voxwall::node voxwall::view)
