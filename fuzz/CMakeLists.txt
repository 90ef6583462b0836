# libFuzzer targets. Built with clang only, either from the top level (-DIMOS_BUILD_FUZZ=ON) or
# on their own, which needs nothing but clang and libzip:
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++-14 && cmake --build build-fuzz
# The target compiles the npz sources itself, instrumented, instead of linking imos_core.
cmake_minimum_required(VERSION 3.25)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(imos_fuzz LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
  endif()
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
endif()

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "The fuzz targets need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()

set(IMOS_CORE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../core)
set(fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer -g -O1)

file(GLOB npy_detail_sources CONFIGURE_DEPENDS ${IMOS_CORE_DIR}/io/detail/npy_*.cpp)
add_executable(npz_fuzz npz_fuzz.cpp ${IMOS_CORE_DIR}/io/npz.cpp ${npy_detail_sources})
target_include_directories(npz_fuzz PRIVATE ${IMOS_CORE_DIR})
target_link_libraries(npz_fuzz PRIVATE PkgConfig::LIBZIP)
target_compile_options(npz_fuzz PRIVATE ${fuzz_flags})
target_link_options(npz_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

# The restricted unpickler of the GRAB importer (fuzz/pickle/CMakeLists.txt; also standalone).
add_subdirectory(pickle)
