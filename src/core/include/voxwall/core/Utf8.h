// voxwall/core/Utf8.h — UTF-8 checks for text that comes from files (channel names, labels).
//
// Names are stored in JSON (the store's manifest), which must be valid UTF-8: a name cut at a
// byte count inside a character, or raw bytes of another encoding, would make the manifest
// unwritable at the very end of a convert. These cut at character boundaries and replace what is
// not UTF-8, so a name read from any file can be stored.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace voxwall {

/// Length of the valid UTF-8 sequence at s[at] (1..4), or 0 when none starts there (a stray
/// continuation byte, an overlong form, a surrogate, a code point above U+10FFFF, a cut
/// sequence).
inline size_t utf8SequenceLength(std::string_view s, size_t at) {
    const auto byte = [&](size_t k) { return uint8_t(s[at + k]); };
    const uint8_t b0 = byte(0);
    if (b0 < 0x80) return 1;
    size_t n = 0;
    uint32_t cp = 0;
    if ((b0 & 0xE0) == 0xC0) {
        n = 2;
        cp = b0 & 0x1Fu;
    } else if ((b0 & 0xF0) == 0xE0) {
        n = 3;
        cp = b0 & 0x0Fu;
    } else if ((b0 & 0xF8) == 0xF0) {
        n = 4;
        cp = b0 & 0x07u;
    } else {
        return 0;
    }
    if (s.size() - at < n) return 0;
    for (size_t k = 1; k < n; ++k) {
        if ((byte(k) & 0xC0) != 0x80) return 0;
        cp = (cp << 6) | (byte(k) & 0x3Fu);
    }
    const uint32_t least = n == 2 ? 0x80 : n == 3 ? 0x800 : 0x10000;
    if (cp < least || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
    return n;
}

/// Whether s is valid UTF-8 throughout.
inline bool isValidUtf8(std::string_view s) {
    for (size_t at = 0; at < s.size();) {
        const size_t n = utf8SequenceLength(s, at);
        if (n == 0) return false;
        at += n;
    }
    return true;
}

/// s with each byte that starts no valid UTF-8 sequence replaced by `replacement`.
inline std::string toValidUtf8(std::string_view s, char replacement = '?') {
    std::string out;
    out.reserve(s.size());
    for (size_t at = 0; at < s.size();) {
        const size_t n = utf8SequenceLength(s, at);
        if (n == 0) {
            out += replacement;
            ++at;
        } else {
            out.append(s.substr(at, n));
            at += n;
        }
    }
    return out;
}

/// The longest prefix of s of at most maxBytes bytes that does not end inside a character
/// (s is taken as UTF-8; a byte that is no part of a valid sequence counts as one character).
inline std::string_view utf8Prefix(std::string_view s, size_t maxBytes) {
    size_t at = 0;
    while (at < s.size()) {
        const size_t n = utf8SequenceLength(s, at);
        const size_t step = n == 0 ? 1 : n;
        if (at + step > maxBytes) break;
        at += step;
    }
    return s.substr(0, at);
}

}  // namespace voxwall
