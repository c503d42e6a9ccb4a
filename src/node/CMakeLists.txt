# node: the MPI-free node engine — frame states, the refinement clock, the tile loader thread,
# the node renderer (a node's tiles, their progressively refined textures and the fallback),
# camera paths, the frame transports' interface and the local one, the tile assignment and the
# render front-end (ClusterMaster) over any transport. One process and every MPI rank run it.
voxwall_module(NAME node DEPENDS core wall store view render LIBS nlohmann_json::nlohmann_json)
