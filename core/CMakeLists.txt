# imos_core: the torch-free stages (Eigen and the standard library, plus libzip, OpenMesh and
# tinygltf at the I/O boundary). imos_learn: the stages that use libtorch.
# Each stage is a folder; every .cpp in it (outside detail/ tests) belongs to its library.
set(IMOS_CORE_STAGES math io body objects data text fit net synth)
set(IMOS_LEARN_STAGES model train eval baselines)

set(core_sources)
foreach(stage ${IMOS_CORE_STAGES})
  file(GLOB_RECURSE s CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/*.cpp)
  list(APPEND core_sources ${s})
endforeach()
add_library(imos_core STATIC ${core_sources})
target_include_directories(imos_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(imos_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE PkgConfig::LIBZIP)
target_compile_definitions(imos_core PRIVATE
  IMOS_SOURCE_ASSETS_DIR="${IMOS_SOURCE_ASSETS}"
  IMOS_INSTALL_ASSETS_DIR="${CMAKE_INSTALL_FULL_DATADIR}/imos/assets")
target_compile_options(imos_core PRIVATE -Wall -Wextra)

# OpenMesh (mesh I/O, decimation) and tinygltf (glTF export) are header/lib deps of io/.
find_library(OPENMESH_CORE OpenMeshCore REQUIRED)
find_library(OPENMESH_TOOLS OpenMeshTools REQUIRED)
target_link_libraries(imos_core PRIVATE ${OPENMESH_CORE} ${OPENMESH_TOOLS})
target_compile_definitions(imos_core PRIVATE _USE_MATH_DEFINES)
# Debian's libtinygltf-dev: tiny_gltf.h plus libtinygltf.so (the implementation, built with
# nlohmann-json and stb); io/gltf_export.cpp includes the header only.
find_package(TinyGLTF CONFIG REQUIRED)
target_link_libraries(imos_core PRIVATE TinyGLTF::TinyGLTF)

# The object meshes' disk cache is keyed by the code that builds them: every source of objects/
# and of the stages it may include (math/, io/), the Eigen and OpenMesh headers that carry
# their versions, and the compiler and flags (cmake/mesh_generator_hash.cmake).
file(GLOB_RECURSE mesh_generator_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/math/*.h ${CMAKE_CURRENT_SOURCE_DIR}/math/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.h ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/objects/*.h ${CMAKE_CURRENT_SOURCE_DIR}/objects/*.cpp)
get_target_property(eigen_include_dirs Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
find_file(EIGEN_MACROS_H Eigen/src/Core/util/Macros.h PATHS ${eigen_include_dirs} NO_DEFAULT_PATH REQUIRED)
find_file(OPENMESH_CONFIG_H OpenMesh/Core/System/config.h REQUIRED)
list(APPEND mesh_generator_sources ${EIGEN_MACROS_H} ${OPENMESH_CONFIG_H})
string(TOUPPER "${CMAKE_BUILD_TYPE}" build_type)
set(mesh_toolchain "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${build_type}}")
string(REPLACE ";" "|" mesh_generator_list "${mesh_generator_sources}")
set(mesh_generator_hash_h ${CMAKE_CURRENT_BINARY_DIR}/generated/objects/detail/mesh_generator_hash.h)
add_custom_command(OUTPUT ${mesh_generator_hash_h}
  COMMAND ${CMAKE_COMMAND} -DOUT=${mesh_generator_hash_h} -DBASE=${CMAKE_SOURCE_DIR}
          "-DSOURCES=${mesh_generator_list}" "-DTOOLCHAIN=${mesh_toolchain}"
          -P ${CMAKE_SOURCE_DIR}/cmake/mesh_generator_hash.cmake
  DEPENDS ${mesh_generator_sources} ${CMAKE_SOURCE_DIR}/cmake/mesh_generator_hash.cmake
  COMMENT "Hashing the object mesh generator's sources"
  VERBATIM)
target_sources(imos_core PRIVATE ${mesh_generator_hash_h})
target_include_directories(imos_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

if(IMOS_WITH_TORCH)
  set(learn_sources)
  foreach(stage ${IMOS_LEARN_STAGES})
    file(GLOB_RECURSE s CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/*.cpp)
    list(APPEND learn_sources ${s})
  endforeach()
  if(learn_sources)
    add_library(imos_learn STATIC ${learn_sources})
    target_link_libraries(imos_learn PUBLIC imos_core ${TORCH_LIBRARIES})
    # <torch/torch.h> costs ~30 s per translation unit: compile it once.
    target_precompile_headers(imos_learn PRIVATE <torch/torch.h>)
    target_compile_options(imos_learn PRIVATE -Wno-unused-parameter)
  endif()
endif()

# The CLI: `imos` is torch-free (it starts in milliseconds); `imos train` execs imos-learn.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(imos ${cli_sources})
target_link_libraries(imos PRIVATE imos_core)
target_compile_definitions(imos PRIVATE IMOS_VERSION_STRING="${PROJECT_VERSION}")
install(TARGETS imos RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET imos_learn)
  file(GLOB learn_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/learn/*.cpp)
  add_executable(imos-learn ${learn_cli_sources} ${CMAKE_CURRENT_SOURCE_DIR}/cli/args.cpp)
  target_link_libraries(imos-learn PRIVATE imos_learn)
  install(TARGETS imos-learn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
