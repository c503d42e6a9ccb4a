// fuzz/camera_path.cpp — camera paths (`render --camera-path FILE`, src/node CameraPath): the
// input is path.json.
//
// Through CameraPath::load over the default view, as the render front-end reads it. A path it
// accepts must give a valid view for the first, a middle and the last frame of every segment,
// and ask for at most CameraPath::kMaxFrames frames in all.
#include <cstdint>
#include <span>

#include "FuzzSupport.h"
#include "voxwall/node/CameraPath.h"

using namespace voxwall;
using namespace voxwall::node;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const auto path = fuzz::writeInput({data, size}, "path.json");
    fuzz::expectOnlyInputErrors([&] {
        const CameraPath p = CameraPath::load(path, view::ViewParams{});
        int64_t frames = 0;
        for (const auto& seg : p.segments()) {
            frames += seg.frames;
            for (const int i : {0, seg.frames / 2, seg.frames - 1}) {
                try {
                    seg.viewAt(i).validate("frame");
                } catch (const ValueError& e) {
                    fail<InternalError>(path, "an accepted path gives an invalid view: {}",
                                        e.what());
                }
            }
        }
        if (frames < 1 || frames > CameraPath::kMaxFrames)
            fail<InternalError>(path, "an accepted path has {} frames", frames);
    });
    return 0;
}
