// JsonFile.cpp — nlohmann's SAX parser feeding a DOM builder that enforces JsonLimits.
#include "voxwall/core/JsonFile.h"

#include <optional>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"

namespace voxwall {

namespace {

using json = nlohmann::json;

/// Builds the DOM as nlohmann's own json_sax_dom_parser does (a stack of open containers, the
/// object slot a key opened), counting values and depth. Linear: each event is O(1) amortised,
/// unlike the parser-callback builder, which scans the parent for discarded values after every
/// closing bracket (quadratic in a long list of arrays or objects).
class BoundedBuilder {
  public:
    explicit BoundedBuilder(const JsonLimits& limits) : mLimits(limits) {}

    bool null() { return add(nullptr); }
    bool boolean(bool v) { return add(v); }
    bool number_integer(json::number_integer_t v) { return add(v); }
    bool number_unsigned(json::number_unsigned_t v) { return add(v); }
    bool number_float(json::number_float_t v, const json::string_t&) { return add(v); }
    bool string(json::string_t& v) { return add(std::move(v)); }
    bool binary(json::binary_t& v) { return add(json::binary(std::move(v))); }

    bool start_object(std::size_t) { return open(json::value_t::object); }
    bool start_array(std::size_t) { return open(json::value_t::array); }
    bool end_object() { return close(); }
    bool end_array() { return close(); }
    bool key(json::string_t& k) {
        mSlot = &(*mStack.back())[std::move(k)];  // a repeated key: the last value wins
        return true;
    }

    bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) {
        // "[json.exception.parse_error.101] parse error at line 1, column 2: ..." without the
        // library's tag: the caller puts the file's name in front.
        std::string_view what = e.what();
        if (const size_t tag = what.find("] "); what.starts_with("[json.") && tag != what.npos)
            what.remove_prefix(tag + 2);
        mError = fmt::format("not valid JSON: {}", what);
        return false;
    }

    json& root() { return mRoot; }
    const std::optional<std::string>& error() const { return mError; }

  private:
    template <class V>
    bool add(V&& v) {
        json* slot = place();
        if (!slot) return false;
        *slot = json(std::forward<V>(v));
        return true;
    }

    /// The slot for the next value (the root, an array's new element, or the key's slot); null
    /// when the value count is over the limit.
    json* place() {
        if (++mValues > mLimits.maxValues) {
            mError = fmt::format("JSON holds more than {} values", mLimits.maxValues);
            return nullptr;
        }
        if (mStack.empty()) return &mRoot;
        json& top = *mStack.back();
        if (top.is_array()) return &top.emplace_back();
        return mSlot;
    }

    bool open(json::value_t type) {
        if (int(mStack.size()) >= mLimits.maxDepth) {
            mError = fmt::format("JSON nested deeper than {} levels", mLimits.maxDepth);
            return false;
        }
        json* slot = place();
        if (!slot) return false;
        *slot = json(type);
        mStack.push_back(slot);
        return true;
    }

    bool close() {
        mStack.pop_back();
        return true;
    }

    const JsonLimits& mLimits;
    json mRoot;
    std::vector<json*> mStack;  ///< open arrays and objects, outermost first
    json* mSlot = nullptr;      ///< where the value after an object's key goes
    uint64_t mValues = 0;
    std::optional<std::string> mError;
};

void checkSize(const std::filesystem::path& where, uint64_t bytes, const JsonLimits& limits) {
    if (bytes > limits.maxBytes)
        fail<FormatError>(where, "JSON of {} bytes is larger than the {} MiB such a file may be",
                          bytes, limits.maxBytes >> 20);
}

}  // namespace

json parseJson(std::string_view text, const std::filesystem::path& where,
               const JsonLimits& limits) {
    checkSize(where, text.size(), limits);
    BoundedBuilder builder(limits);
    bool ok = false;
    try {
        ok = json::sax_parse(text, &builder, json::input_format_t::json, /*strict=*/true,
                             limits.comments);
    } catch (const std::bad_alloc&) {
        fail<FormatError>(where, "out of memory parsing its JSON ({} bytes)", text.size());
    } catch (const json::exception& e) {
        fail<FormatError>(where, "not valid JSON: {}", e.what());
    }
    // A value past a limit ends the parse early: the partial DOM is dropped with the builder.
    if (!ok || builder.error())
        fail<FormatError>(where, "{}", builder.error().value_or("not valid JSON"));
    return std::move(builder.root());
}

json readJsonFile(const InputFile& file, const JsonLimits& limits) {
    checkSize(file.path(), file.size(), limits);
    std::string text(size_t(file.size()), '\0');
    file.readAt(0, std::as_writable_bytes(std::span(text.data(), text.size())));
    return parseJson(text, file.path(), limits);
}

json readJsonFile(const std::filesystem::path& file, const JsonLimits& limits) {
    return readJsonFile(InputFile(file), limits);
}

}  // namespace voxwall
