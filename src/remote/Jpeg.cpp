// encodeJpeg and randomToken: the picture the page shows, and the secret it needs.
#include <sys/random.h>

#include <turbojpeg.h>

#include <memory>

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/remote/RemoteServer.h"

namespace voxwall::remote {

std::string encodeJpeg(const render::Image& image, int quality) {
    VOXWALL_CHECK(image.width > 0 && image.height > 0 &&
                  image.rgba.size() == size_t(image.width) * size_t(image.height) * 4);
    std::unique_ptr<void, int (*)(tjhandle)> tj(tjInitCompress(), tjDestroy);
    if (!tj) throw RuntimeError("remote: cannot start the JPEG encoder");
    unsigned char* out = nullptr;
    unsigned long size = 0;
    if (tjCompress2(tj.get(), image.rgba.data(), image.width, image.width * 4, image.height,
                    TJPF_RGBA, &out, &size, TJSAMP_420, quality, TJFLAG_FASTDCT) != 0) {
        tjFree(out);
        throw RuntimeError(
            fmt::format("remote: JPEG encoding failed: {}", tjGetErrorStr2(tj.get())));
    }
    std::string jpeg(reinterpret_cast<const char*>(out), size);
    tjFree(out);
    return jpeg;
}

std::string randomToken() {
    unsigned char bytes[16];
    size_t got = 0;
    while (got < sizeof bytes) {
        const ssize_t n = ::getrandom(bytes + got, sizeof bytes - got, 0);
        if (n < 0) throw RuntimeError("remote: no random bits for the token (getrandom failed)");
        got += size_t(n);
    }
    std::string token;
    for (unsigned char b : bytes) token += fmt::format("{:02x}", b);
    return token;
}

}  // namespace voxwall::remote
