// PyCommon.h — what the Python module's parts share: the store object, numpy arrays that own
// voxwall's buffers, and the error translation.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

#include "voxwall/core/Error.h"
#include "voxwall/store/VolumeStore.h"

namespace voxwall::python {

namespace py = pybind11;

/// voxwall.Store: an open store (its manifest read and checked; bricks read on demand). close()
/// drops it; every use after that is a ValueError, as for a closed Python file.
class Store {
  public:
    explicit Store(const std::string& path);
    const store::VolumeStore& get() const;
    std::shared_ptr<store::VolumeStore> shared() const;
    const std::string& path() const { return mPath; }
    void close() { mStore.reset(); }
    bool closed() const { return !mStore; }
    /// What the last read cost, and every read so far.
    store::ReadStats lastRead, totalRead;

  private:
    std::string mPath;
    std::shared_ptr<store::VolumeStore> mStore;
};

/// A numpy array of `dtype` and `shape` over `data` (moved into the array's owner: no copy).
inline py::array ownedArray(std::vector<std::byte>&& data, const py::dtype& dtype,
                            std::vector<py::ssize_t> shape) {
    auto* owned = new std::vector<std::byte>(std::move(data));
    py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<std::byte>*>(p); });
    return py::array(dtype, std::move(shape), {}, owned->data(), owner);
}

/// ReadStats as {"bytes_read", "bricks_read", "bricks_empty"}.
py::dict statsDict(const store::ReadStats& s);

void bindErrors(py::module_& m);
void bindStore(py::module_& m);
void bindConvert(py::module_& m);
void bindRender(py::module_& m);

}  // namespace voxwall::python
