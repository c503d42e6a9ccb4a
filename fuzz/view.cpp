// fuzz/view.cpp — view files (`--view FILE`, src/view ViewParams): the input is view.json.
//
// Through ViewParams::load (the bounded JSON reader, comments allowed). A view it accepts must
// round-trip: fromJson(toJson()) gives the same view.
#include <cstdint>
#include <span>

#include "FuzzSupport.h"
#include "voxwall/view/ViewParams.h"

using namespace voxwall;
using namespace voxwall::view;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const auto path = fuzz::writeInput({data, size}, "view.json");
    fuzz::expectOnlyInputErrors([&] {
        const ViewParams v = ViewParams::load(path);
        if (ViewParams::fromJson(v.toJson(), path) != v)
            fail<InternalError>(path, "toJson/fromJson round trip changed the view");
    });
    return 0;
}
