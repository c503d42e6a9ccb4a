// SourceReader.cpp — scalar type names and byte swapping shared by the format readers.
#include "voxwall/io/SourceReader.h"

#include <algorithm>

namespace voxwall::io {

std::string_view scalarTypeName(ScalarType t) {
    switch (t) {
        case ScalarType::UInt8:
            return "uint8";
        case ScalarType::Int8:
            return "int8";
        case ScalarType::UInt16:
            return "uint16";
        case ScalarType::Int16:
            return "int16";
        case ScalarType::UInt32:
            return "uint32";
        case ScalarType::Int32:
            return "int32";
        case ScalarType::Float32:
            return "float32";
        case ScalarType::Float64:
            return "float64";
    }
    return "?";
}

std::optional<ScalarType> parseScalarType(std::string_view s) {
    for (auto t : {ScalarType::UInt8, ScalarType::Int8, ScalarType::UInt16, ScalarType::Int16,
                   ScalarType::UInt32, ScalarType::Int32, ScalarType::Float32, ScalarType::Float64})
        if (s == scalarTypeName(t)) return t;
    if (s == "u8") return ScalarType::UInt8;
    if (s == "u16") return ScalarType::UInt16;
    if (s == "float") return ScalarType::Float32;
    if (s == "double") return ScalarType::Float64;
    return std::nullopt;
}

void byteSwap(std::span<std::byte> data, size_t bytes) {
    if (bytes <= 1) return;
    for (size_t i = 0; i + bytes <= data.size(); i += bytes)
        std::reverse(data.begin() + ptrdiff_t(i), data.begin() + ptrdiff_t(i + bytes));
}

}  // namespace voxwall::io
