// voxwall/cluster/DistributedConvert.h — `mpirun -np N voxwall convert IN OUT`: the convert in
// shares (store/Converter.h), one per rank. MPI-free header; the MPI code is private to the
// module (the only one that may use MPI; the store module knows nothing of ranks).
//
// Every rank opens the input and plans the same manifest; rank 0 creates OUT.partial (locked,
// StoreOutput.h) and the ranks meet; rank r codes run r of the shards (store::shareShards: up to
// as many ranks as shards have work), reading only its shards' regions and writing its own shard
// files into OUT.partial; the others send rank 0 their progress after their part of every brick
// layer and their part at the end; rank 0 shows the whole job's
// progress, merges the parts, makes the levels above the bricks, writes the shard table and the
// manifest last and renames the store into place: a reader sees the old store, the whole new
// one, or none. The store is byte for byte what one process writes (the manifest's "created"
// time aside).
//
// Faults: a rank's error goes to rank 0, which removes OUT.partial and ends the job with one line
// naming the rank (its exit code). A rank that sends nothing within the deadline
// ($VOXWALL_MPI_DEADLINE, MpiSession.h) is named and ends the job the same way; a killed rank
// ends it through Open MPI (which names it); what it leaves in OUT.partial is removed by a
// janitor process rank 0 starts, once rank 0 is gone without having committed.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>

#include "voxwall/store/Converter.h"

namespace voxwall::cluster {

struct ConvertRequest {
    /// Opens the input (on every rank; each reads only its own slabs).
    std::function<std::unique_ptr<io::VolumeReader>()> openInput;
    std::filesystem::path store;
    store::ConvertOptions options;  ///< progress (quiet or not) is shown by rank 0
    /// Rank 0, after the commit: the store's manifest and the job's wall seconds.
    std::function<void(const store::Manifest&, double seconds)> report;
};

/// Runs the convert over the ranks of the MPI job (under guardLaunch); one process without MPI
/// or with -np 1. Returns the exit code.
int runDistributedConvert(const ConvertRequest& request);

}  // namespace voxwall::cluster
