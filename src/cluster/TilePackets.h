// TilePackets.h — a node's tiles of one frame as one message: a JSON header (per tile: place,
// level, timings, image size) followed by the raw RGBA bytes of each (downscaled) image.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "NodeNames.h"

namespace voxwall::cluster {

std::string packTiles(const std::vector<TilePacket>& tiles, const NodeStats& stats);
/// FormatError if the bytes are not a packet (a version mismatch between nodes).
FrameTiles unpackTiles(std::string_view bytes, int rank, const std::string& host);

}  // namespace voxwall::cluster
