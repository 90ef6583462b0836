# imos._core (pybind11, built for /usr/bin/python3) plus the pure-Python package around it,
# assembled in build/python/imos so that PYTHONPATH=build/python works from the source root.
file(GLOB binding_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(_core ${binding_sources})
# Torch-free, as the `imos` CLI: Blender imports it without starting libtorch.
target_link_libraries(_core PRIVATE imos_core)
target_compile_definitions(_core PRIVATE IMOS_VERSION="${PROJECT_VERSION}")
set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${IMOS_PYTHON_DIR}/imos)

file(GLOB py_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/imos/*.py)
set(py_outputs)
foreach(src ${py_sources})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${IMOS_PYTHON_DIR}/imos/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${IMOS_PYTHON_DIR}/imos/${name}
    DEPENDS ${src})
  list(APPEND py_outputs ${IMOS_PYTHON_DIR}/imos/${name})
endforeach()
add_custom_target(imos_python ALL DEPENDS ${py_outputs})
add_dependencies(_core imos_python)

# Debian's Python looks in /usr/lib/python3/dist-packages and /usr/local/lib/python3.X/dist-packages.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(py_install_dir lib/python3/dist-packages/imos)
else()
  set(py_install_dir lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages/imos)
endif()
install(TARGETS _core LIBRARY DESTINATION ${py_install_dir})
install(FILES ${py_sources} DESTINATION ${py_install_dir})
