# python: the `voxwall` Python module — pybind11 over the store (open, read, progressive reads),
# the converter (numpy arrays, slabs, files) and the node engine (plan, render), numpy in and
# out (docs/PYTHON.md). Built into build/python/voxwall (PYTHONPATH=build/python), installed into
# the system Python's site-packages, tested by pytest under ctest (label "python").
#
# Debian's interpreter and numpy: a pyenv or virtualenv python first on PATH would give a module
# for another ABI (or without numpy), so /usr/bin/python3 unless Python3_EXECUTABLE says else.
set(voxwall_python_deps core io wall store view render display node)
voxwall_check_module_deps(python ${voxwall_python_deps})

if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 2.10 CONFIG REQUIRED)

file(GLOB python_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
pybind11_add_module(voxwall_python MODULE NO_EXTRAS ${python_srcs})
set(package_dir ${CMAKE_BINARY_DIR}/python/voxwall)
set_target_properties(voxwall_python PROPERTIES
  OUTPUT_NAME _voxwall
  LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_include_directories(voxwall_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
foreach(m ${voxwall_python_deps})
  target_link_libraries(voxwall_python PRIVATE voxwall::${m})
endforeach()
target_compile_definitions(voxwall_python PRIVATE VOXWALL_VERSION="${PROJECT_VERSION}")

# The pure-Python part of the package, copied next to the extension (configure_file re-runs
# CMake when one changes).
file(GLOB package_py CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/voxwall/*.py)
foreach(f ${package_py})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${package_dir}/${name} COPYONLY)
endforeach()

# The interpreter's own site-packages (Debian: /usr/lib/python3/dist-packages), where `import
# voxwall` finds it without PYTHONPATH.
set(VOXWALL_PYTHON_INSTALL_DIR ${Python3_SITEARCH} CACHE PATH
  "Where cmake --install puts the voxwall package (default: the interpreter's site-packages)")
# The DICOM (GDCM) module goes into the package too: the package points the reader at it, so a
# DICOM convert works once the build tree is gone.
install(TARGETS voxwall_python LIBRARY DESTINATION ${VOXWALL_PYTHON_INSTALL_DIR}/voxwall)
install(TARGETS voxwall_gdcm LIBRARY DESTINATION ${VOXWALL_PYTHON_INSTALL_DIR}/voxwall)
install(FILES ${package_py} DESTINATION ${VOXWALL_PYTHON_INSTALL_DIR}/voxwall)

# pytest over test/, with the module from the build tree and the voxwall command to compare with
# (and the build tree, to install it into a temporary root).
add_test(NAME python_tests
  COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test)
set_tests_properties(python_tests PROPERTIES
  LABELS python
  TIMEOUT 300
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;VOXWALL_EXE=$<TARGET_FILE:voxwall>;VOXWALL_MRI_HEAD=${VOXWALL_MRI_HEAD};PYTHONDONTWRITEBYTECODE=1;VOXWALL_BUILD_DIR=${CMAKE_BINARY_DIR};VOXWALL_PYTHON_INSTALL_DIR=${VOXWALL_PYTHON_INSTALL_DIR};VOXWALL_CMAKE=${CMAKE_COMMAND}")
add_dependencies(voxwall_python voxwall)
