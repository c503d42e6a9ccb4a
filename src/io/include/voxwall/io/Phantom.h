// voxwall/io/Phantom.h — deterministic built-in volumes, generated slice by slice.
//
// sheppLogan3D: the 3D Shepp–Logan head phantom (Kak & Slaney's ellipsoids, the "modified"
// contrast), for the demo and exact tests. synthetic: nested ellipsoid shells with texture and
// hash noise on an empty background, the structured stand-in for giga-scale data in benchmarks.
// histology: an RGBA uint8 stand-in for stained colour sections (the paper's data type): inside
// the same outer ellipsoid, pink translucent stroma with fibres, clear lumens and dense
// purple nuclei on a jittered grid (in one cell of four, cells of max(dims) / 32 voxels); clear
// outside.
// All are pure functions of (dims, type, seed): the same call gives the same bytes.
#pragma once

#include <memory>

#include "voxwall/io/VolumeReader.h"

namespace voxwall::io {

std::unique_ptr<VolumeReader> sheppLogan3D(Vec3i dims, SampleType type = SampleType::UInt8);
std::unique_ptr<VolumeReader> synthetic(Vec3i dims, SampleType type = SampleType::UInt8,
                                        uint32_t seed = 1);
std::unique_ptr<VolumeReader> histology(Vec3i dims, uint32_t seed = 1);

}  // namespace voxwall::io
