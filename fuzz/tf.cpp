// fuzz/tf.cpp — the transfer function files of `--tf` (src/render TransferFunction): the input's
// first byte picks the format (even: a ParaView colour map, tf.json; odd: an ImageVis3D table,
// tf.1dt), the rest is the file.
//
// Through TransferFunction::resolve, as `voxwall render --tf FILE` reads it (the bounded JSON
// reader of voxwall/core/JsonFile.h for ParaView maps). A map it accepts must then be usable:
// every table entry in [0, 1], the maximum-opacity and half-opacity queries, and its ParaView
// export read back through the same reader.
#include <cmath>
#include <cstdint>
#include <span>

#include "FuzzSupport.h"
#include "voxwall/core/JsonFile.h"
#include "voxwall/render/TransferFunction.h"

using namespace voxwall;
using namespace voxwall::render;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size == 0) return 0;
    const std::string name = data[0] % 2 == 0 ? "tf.json" : "tf.1dt";
    const auto path = fuzz::writeInput({data + 1, size - 1}, name);
    fuzz::expectOnlyInputErrors([&] {
        const TransferFunction tf = TransferFunction::resolve(path.string());
        for (const auto& e : tf.lut())
            for (float c : e)
                if (!(c >= 0.0f && c <= 1.0f))
                    fail<InternalError>(path, "table entry {} is outside [0, 1]", c);
        const double half = tf.halfOpacityPoint() + tf.maxAlpha(0.25, 0.75);
        if (!std::isfinite(half)) fail<InternalError>(path, "opacity queries are not finite");
        const auto window = tf.window().value_or(std::array<double, 2>{0, 1});
        (void)parseJson(tf.toParaView(window[0], window[1]).dump(), path, kJsonTransferFunction);
    });
    return 0;
}
