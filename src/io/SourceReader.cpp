// SourceReader.cpp — scalar type names and byte swapping shared by the format readers.
#include "voxwall/io/SourceReader.h"

#include <algorithm>

#include "voxwall/core/EnumNames.h"

namespace voxwall::io {

namespace {
constexpr EnumName<ScalarType> kScalarTypes[] = {
    {ScalarType::UInt8, "uint8"},     {ScalarType::Int8, "int8"},
    {ScalarType::UInt16, "uint16"},   {ScalarType::Int16, "int16"},
    {ScalarType::UInt32, "uint32"},   {ScalarType::Int32, "int32"},
    {ScalarType::Float32, "float32"}, {ScalarType::Float64, "float64"}};
// Other names the command line accepts.
constexpr EnumName<ScalarType> kScalarTypeAliases[] = {{ScalarType::UInt8, "u8"},
                                                       {ScalarType::UInt16, "u16"},
                                                       {ScalarType::Float32, "float"},
                                                       {ScalarType::Float64, "double"}};
}  // namespace

std::string_view scalarTypeName(ScalarType t) {
    return enumName(kScalarTypes, t);
}

std::optional<ScalarType> parseScalarType(std::string_view s) {
    if (const auto t = enumValue(kScalarTypes, s)) return t;
    return enumValue(kScalarTypeAliases, s);
}

void byteSwap(std::span<std::byte> data, size_t bytes) {
    if (bytes <= 1) return;
    for (size_t i = 0; i + bytes <= data.size(); i += bytes)
        std::reverse(data.begin() + ptrdiff_t(i), data.begin() + ptrdiff_t(i + bytes));
}

}  // namespace voxwall::io
